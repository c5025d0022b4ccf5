"""External planners: ENHSP through Unified Planning, or any command that prints a plan.

Both write the flattened task (Fig. 3.2) as plain PDDL 2.1 — the domain
flattened, the problem with the observed state as its initial state and the
requested goal — run the planner with the budget as a hard limit, and map
the plan back to MMA steps through the flattening map.
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import tempfile
import time
from pathlib import Path

from flexrr.deadline import Deadline, deadline_of
from flexrr.lang.flatten import flatten
from flexrr.lang.planfile import parse_plan_text
from flexrr.lang.write import number_text, write_pddl_domain
from flexrr.plan.planner import PlanResult, PlanStatus
from flexrr.task.plan import Plan, bind_plan
from flexrr.task.task import Goal, State, Task

_STEP = re.compile(
    r"^\s*(?:\d+(?:\.\d*)?\s*:\s*)?\(\s*([a-zA-Z][\w\-]*(?:\s+[a-zA-Z][\w\-]*)*)\s*\)", re.MULTILINE
)


def goal_text(task: Task, goal: Goal) -> str:
    parts = [task.atoms[a] for a in sorted(goal.pos)]
    parts += [f"(not {task.atoms[a]})" for a in sorted(goal.neg)]
    parts += [c.text for c in goal.numeric]
    return "(and " + " ".join(parts) + ")" if parts else "(and)"


def problem_text(task: Task, state: State, goal: Goal) -> str:
    """A plain PDDL problem: the task's objects, ``state`` as the initial state, ``goal`` as the goal."""
    problem = task.problem
    objects = [*task.domain.constants, *problem.objects]
    lines = [f"(define (problem {problem.name})", f"(:domain {task.domain.name})"]
    lines.append(
        "(:objects " + " ".join(f"{o} - {t}" for o, t in objects if (o, t) not in task.domain.constants) + ")"
    )
    init = list(task.atom_names(state))
    init += [f"(= {name} {number_text(v)})" for name, v in task.fluent_values(state).items() if v is not None]
    lines.append("(:init " + "\n       ".join(init) + ")")
    lines.append(f"(:goal {goal_text(task, goal)})")
    return "\n".join(lines) + "\n)\n"


def write_flattened(task: Task, state: State, goal: Goal, directory: Path) -> tuple[Path, Path]:
    flat, _ = flatten(task.domain)
    domain_path = directory / "domain.pddl"
    problem_path = directory / "problem.pddl"
    domain_path.write_text(write_pddl_domain(flat), encoding="utf-8")
    problem_path.write_text(problem_text(task, state, goal), encoding="utf-8")
    return domain_path, problem_path


def plan_from_steps(task: Task, text: str, source: str) -> Plan:
    """Bind a plan printed by a planner (flattened action names) to the task."""
    lines = [m.group(0).strip() for m in _STEP.finditer(text)]
    body = "\n".join(re.sub(r"^\s*\d+(?:\.\d*)?\s*:\s*", "", ln) for ln in lines)
    return bind_plan(task, parse_plan_text(body, source), source)


class CommandPlanner:
    """Any planner run as a command template with ``{domain}``, ``{problem}`` and optionally ``{plan}``.

    The plan is read from the ``{plan}`` file when the template names one and
    it exists, from standard output otherwise. The command runs in its own
    process group, killed when the budget runs out.
    """

    name = "cmd"

    def __init__(self, template: str) -> None:
        if "{domain}" not in template or "{problem}" not in template:
            raise ValueError("a planner command needs {domain} and {problem} in it")
        self.template = template

    def solve(self, task: Task, state: State, goal: Goal, timeout_s: float | Deadline) -> PlanResult:
        deadline = deadline_of(timeout_s)
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="flexrr-plan-") as tmp:
            directory = Path(tmp)
            domain_path, problem_path = write_flattened(task, state, goal, directory)
            plan_path = directory / "plan.txt"
            words = [
                w.format(domain=domain_path, problem=problem_path, plan=plan_path)
                for w in shlex.split(self.template)
            ]
            try:
                proc = subprocess.Popen(
                    words, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
                )
            except OSError as exc:
                return PlanResult(
                    PlanStatus.UNSOLVABLE, (), self.name, detail=f"cannot run {words[0]}: {exc.strerror}"
                )
            try:
                out, err = proc.communicate(timeout=max(0.001, deadline.left()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
                return PlanResult(PlanStatus.TIMEOUT, (), self.name, time_s=time.perf_counter() - t0)
            text = plan_path.read_text() if plan_path.is_file() else out
            elapsed = time.perf_counter() - t0
            if not _STEP.search(text):
                solved_empty = "found plan" in out.lower() or "solution found" in out.lower()
                if solved_empty:
                    return PlanResult(PlanStatus.SOLVED, (), self.name, time_s=elapsed)
                detail = (
                    (err or out).strip().splitlines()[-1:] if (err or out).strip() else ["no plan printed"]
                )
                return PlanResult(PlanStatus.UNSOLVABLE, (), self.name, time_s=elapsed, detail=detail[0])
            steps = plan_from_steps(task, text, "<planner output>")
            return PlanResult(PlanStatus.SOLVED, steps, self.name, time_s=elapsed)


#: ENHSP's ``-planner`` presets for satisficing planning, and what the build up-enhsp 0.1.1 ships sets for
#: each (read from its ``planners/ENHSP.class``); ``-planner`` overrides every other search option.
#: Pass ``params=f"-planner {name}"`` to :class:`EnhspPlanner`.
ENHSP_PRESETS: dict[str, str] = {
    "sat-hadd": "-h hadd -s gbfs -ties smaller_g",
    "sat-hmrph": "-h hmrp -ha true -s gbfs -ties arbitrary (helpful actions prune the search)",
}


def enhsp_available() -> str | None:
    """None when ENHSP can run (up-enhsp installed, java on PATH); otherwise why not."""
    try:
        import unified_planning  # noqa: F401
        import up_enhsp  # noqa: F401
    except ImportError:
        return "ENHSP needs the 'up-enhsp' and 'unified-planning' packages (pip install 'flexrr[enhsp]')"
    from shutil import which

    if which("java") is None:
        return "ENHSP needs Java: no 'java' on PATH"
    return None


def enhsp_warm_up() -> None:
    """Import Unified Planning and up-enhsp and make UP's ENHSP engine once, as a library caller that plans
    more than once has done: the first call in a process otherwise spends ~3 s importing inside the budget.

    Does nothing when ENHSP cannot run (:func:`enhsp_available` says why).
    """
    if enhsp_available() is not None:
        return
    import unified_planning.shortcuts as ups
    from unified_planning.io import PDDLReader  # noqa: F401

    ups.get_environment().credits_stream = None
    with ups.OneshotPlanner(name="enhsp"):
        pass


class EnhspPlanner:
    """ENHSP (Scala et al.) through the Unified Planning framework's ``OneshotPlanner``.

    ``params`` are ENHSP's own command-line options (e.g. ``"-h hadd -s gbfs -ha true"``); None keeps
    Unified Planning's defaults.
    """

    def __init__(self, params: str | None = None, name: str = "enhsp") -> None:
        self.params = params
        self.name = name

    def solve(self, task: Task, state: State, goal: Goal, timeout_s: float | Deadline) -> PlanResult:
        deadline = deadline_of(timeout_s)
        missing = enhsp_available()
        if missing is not None:
            return PlanResult(PlanStatus.UNSOLVABLE, (), self.name, detail=missing)
        import unified_planning.shortcuts as ups
        from unified_planning.engines import PlanGenerationResultStatus as S
        from unified_planning.io import PDDLReader

        ups.get_environment().credits_stream = None
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="flexrr-enhsp-") as tmp:
            domain_path, problem_path = write_flattened(task, state, goal, Path(tmp))
            try:
                problem = PDDLReader().parse_problem(str(domain_path), str(problem_path))
            except Exception as exc:  # UP's reader rejects some valid PDDL, e.g. (either ...) types
                return PlanResult(
                    PlanStatus.UNSOLVABLE,
                    (),
                    self.name,
                    time_s=time.perf_counter() - t0,
                    detail=f"Unified Planning cannot read the task: {type(exc).__name__}: {exc}",
                )
            options = {} if self.params is None else {"params": {"params": self.params}}
            with ups.OneshotPlanner(name="enhsp", **options) as planner:
                result = planner.solve(problem, timeout=max(0.001, deadline.left()))
        elapsed = time.perf_counter() - t0
        if result.status in (S.SOLVED_SATISFICING, S.SOLVED_OPTIMALLY) and result.plan is not None:
            text = "\n".join(
                f"({a.action.name} {' '.join(str(p) for p in a.actual_parameters)})"
                for a in result.plan.actions
            )
            return PlanResult(
                PlanStatus.SOLVED, plan_from_steps(task, text, "<enhsp>"), self.name, time_s=elapsed
            )
        if result.status == S.TIMEOUT:
            return PlanResult(PlanStatus.TIMEOUT, (), self.name, time_s=elapsed)
        return PlanResult(
            PlanStatus.UNSOLVABLE, (), self.name, time_s=elapsed, detail=str(result.status.name)
        )
