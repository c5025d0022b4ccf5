"""The front door for files: load a domain, a problem, and optionally a plan and an observed state.

``load("rover", "fig6-2", "fig6-2")`` finds shipped files by name (see
:mod:`flexrr.domains`), or takes paths; it parses, checks and grounds them and
binds the plan to the task. With a ``state``, the task is grounded from that
observation when it changes what grounding took as static (a deleted road).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from flexrr import domains
from flexrr.deadline import Deadline
from flexrr.errors import InputError
from flexrr.lang.load import load_domain, load_problem
from flexrr.lang.model import Domain, Problem
from flexrr.lang.planfile import PlanLine, read_plan_file
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, bind_plan
from flexrr.task.stateio import (
    Observation,
    problem_from_observation,
    read_observation,
    state_from_observation,
)
from flexrr.task.task import DEFAULT_TOLERANCE, State, Task


@dataclass(frozen=True)
class Loaded:
    """A grounded task, the state to start from and, when one was given, the bound plan."""

    domain: Domain
    problem: Problem
    task: Task
    state: State
    domain_path: str
    problem_path: str
    state_path: str | None = None
    plan: Plan | None = None
    plan_lines: tuple[PlanLine, ...] = ()
    plan_path: str | None = None
    #: What the caller should tell the user: e.g. a state that lacks the problem's static facts.
    warnings: tuple[str, ...] = ()

    @property
    def source(self) -> str:
        """The file the starting state came from (the state file, else the problem)."""
        return self.state_path or self.problem_path


def load_task(
    domain: str | Path,
    problem: str | Path,
    state: str | Path | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    strict: bool = False,
    deadline: Deadline | None = None,
) -> Loaded:
    """Load and ground ``domain`` and ``problem`` (names of shipped files or paths), from ``state`` if given.

    A state that lacks static facts of the problem (a road, a distance) is
    taken as it is — grounding follows it — with a warning in
    :attr:`Loaded.warnings`; with ``strict`` it is an :class:`InputError`.
    With a ``deadline``, raises :class:`~flexrr.deadline.OutOfTime` once it has passed (checked between
    the files and while grounding).
    """
    clock = deadline if deadline is not None else Deadline.none()
    clock.check()
    domain_path = domains.resolve_domain(str(domain))
    dom = load_domain(domain_path)
    clock.check()
    problem_path = domains.resolve_in(domain_path, str(problem), "problem")
    prob = load_problem(problem_path, dom)
    clock.check()
    task = ground(dom, prob, tolerance=tolerance, deadline=clock)
    notes = (*dom.warnings, *prob.warnings)
    if state is None:
        return Loaded(dom, prob, task, task.init, domain_path, problem_path, warnings=notes)
    state_path = domains.resolve_in(domain_path, str(state), "state")
    obs = read_observation(state_path, dom, prob)
    warnings = _missing_statics(task, obs, state_path, strict)
    start = state_from_observation(task, obs)
    if start is None:  # the observation changes what grounding took as static: ground from it
        task = ground(dom, problem_from_observation(prob, obs), tolerance=tolerance, deadline=clock)
        start = task.init
    return Loaded(dom, prob, task, start, domain_path, problem_path, state_path, warnings=(*notes, *warnings))


def _missing_statics(task: Task, obs: Observation, state_path: str, strict: bool) -> tuple[str, ...]:
    """A warning naming the static facts of the problem that the observation lacks (none: ``()``)."""
    missing = sorted(task.static_atoms - obs.atoms)
    missing += sorted(f for f in task.static_values if obs.fluents.get(f) is None)
    if not missing:
        return ()
    shown = ", ".join(missing[:5]) + (f" and {len(missing) - 5} more" if len(missing) > 5 else "")
    message = (
        f"the state lacks {len(missing)} static fact(s) of the problem ({shown}); "
        "a state is a full observation, static facts included"
    )
    if strict:
        raise InputError(state_path, 1, 1, message)
    return (f"{state_path}: warning: {message}",)


def load_plan(task: Task, domain: str | Path, plan: str | Path) -> tuple[Plan, tuple[PlanLine, ...], str]:
    """Read and bind a plan file (a path, or the name of a plan shipped beside ``domain``)."""
    path = domains.resolve_in(domains.resolve_domain(str(domain)), str(plan), "plan")
    lines = read_plan_file(path)
    return bind_plan(task, lines, path), tuple(lines), path


def load(
    domain: str | Path,
    problem: str | Path,
    plan: str | Path | None = None,
    state: str | Path | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
) -> Loaded:
    """Load a domain and problem, and optionally a plan and an observed state, into one :class:`Loaded`."""
    loaded = load_task(domain, problem, state, tolerance)
    if plan is None:
        return loaded
    bound, lines, path = load_plan(loaded.task, domain, plan)
    return replace(loaded, plan=bound, plan_lines=lines, plan_path=path)


def load_text(
    domain: str | Path, problem_text: str, plan_text: str | None = None, name: str = "problem"
) -> Loaded:
    """Ground a problem given as text on ``domain`` and bind ``plan_text`` (a generated case, a witness).

    ``name`` labels the texts in messages (``name.pddl``, ``name.plan``).
    """
    from flexrr.lang.load import problem_from_text
    from flexrr.lang.planfile import parse_plan_text

    domain_path = domains.resolve_domain(str(domain))
    dom = load_domain(domain_path)
    prob = problem_from_text(problem_text, dom, f"{name}.pddl")
    task = ground(dom, prob)
    loaded = Loaded(dom, prob, task, task.init, domain_path, f"{name}.pddl")
    if plan_text is None:
        return loaded
    lines = parse_plan_text(plan_text, f"{name}.plan")
    return replace(
        loaded, plan=bind_plan(task, lines, name), plan_lines=tuple(lines), plan_path=f"{name}.plan"
    )
