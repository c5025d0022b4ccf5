"""External planners: ENHSP (its jar, run directly), or any command that prints a plan.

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
        words = shlex.split(self.template)
        return run_planner_command(self.name, words, task, state, goal, deadline_of(timeout_s))


def run_planner_command(
    name: str, template: list[str], task: Task, state: State, goal: Goal, deadline: Deadline
) -> PlanResult:
    """Write the flattened task, run ``template`` (words with ``{domain}``/``{problem}``/``{plan}``) until
    ``deadline`` (then its process group is killed), and read the plan it printed or wrote."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="flexrr-plan-") as tmp:
        directory = Path(tmp)
        domain_path, problem_path = write_flattened(task, state, goal, directory)
        plan_path = directory / "plan.txt"
        words = [w.format(domain=domain_path, problem=problem_path, plan=plan_path) for w in template]
        try:
            proc = subprocess.Popen(
                words, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
            )
        except OSError as exc:
            return PlanResult(
                PlanStatus.UNSOLVABLE, (), name, detail=f"cannot run {words[0]}: {exc.strerror}"
            )
        try:
            out, err = proc.communicate(timeout=max(0.001, deadline.left()))
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            return PlanResult(PlanStatus.TIMEOUT, (), name, time_s=time.perf_counter() - t0)
        text = plan_path.read_text() if plan_path.is_file() else out
        return _answer(name, task, text, out, err, time.perf_counter() - t0)


def _answer(name: str, task: Task, text: str, out: str, err: str, elapsed: float) -> PlanResult:
    """What a finished planner process said: its plan, an empty plan, or why it has none."""
    if _STEP.search(text):
        return PlanResult(
            PlanStatus.SOLVED, plan_from_steps(task, text, "<planner output>"), name, time_s=elapsed
        )
    if "found plan" in out.lower() or "solution found" in out.lower():
        return PlanResult(PlanStatus.SOLVED, (), name, time_s=elapsed)
    said = (err or out).strip().splitlines()
    detail = said[-1] if said else "no plan printed"
    if "unsolvable" in out.lower():  # ENHSP: "Problem unsolvable" or "Unsolvable Problem"
        detail = "the planner says the problem is unsolvable"
    return PlanResult(PlanStatus.UNSOLVABLE, (), name, time_s=elapsed, detail=detail)


#: ENHSP's ``-planner`` presets for satisficing planning, and what the build up-enhsp 0.1.1 ships sets for
#: each (read from its ``planners/ENHSP.class``); ``-planner`` overrides every other search option.
#: Pass ``params=f"-planner {name}"`` to :class:`EnhspPlanner`.
ENHSP_PRESETS: dict[str, str] = {
    "sat-hadd": "-h hadd -s gbfs -ties smaller_g",
    "sat-hmrph": "-h hmrp -ha true -s gbfs -ties arbitrary (helpful actions prune the search)",
}
#: ENHSP's options when none are given: Unified Planning's defaults for it.
ENHSP_DEFAULT_PARAMS = "-h hadd -s gbfs"


def enhsp_jar() -> Path | None:
    """The ENHSP jar that the ``up-enhsp`` package ships, found without importing it (or None)."""
    from importlib.util import find_spec

    spec = find_spec("up_enhsp")
    if spec is None or not spec.submodule_search_locations:
        return None
    for folder in spec.submodule_search_locations:
        jar = Path(folder) / "ENHSP" / "enhsp.jar"
        if jar.is_file():
            return jar
    return None


def enhsp_available() -> str | None:
    """None when ENHSP can run (up-enhsp's jar installed, java on PATH); otherwise why not."""
    return _enhsp_missing(enhsp_jar())


def _enhsp_missing(jar: Path | None) -> str | None:
    from shutil import which

    if jar is None:
        return "ENHSP needs the 'up-enhsp' package, which ships its jar (pip install 'flexrr[enhsp]')"
    if which("java") is None:
        return "ENHSP needs Java: no 'java' on PATH"
    return None


class EnhspPlanner:
    """ENHSP (Scala et al.): the jar that ``up-enhsp`` ships, run directly on the flattened task.

    ``params`` are ENHSP's own command-line options (e.g. ``"-h hadd -s gbfs -ha true"``, or ``"-planner
    sat-hmrph"``); None gives Unified Planning's defaults (:data:`ENHSP_DEFAULT_PARAMS`). The JVM runs in its
    own process group, killed at the deadline; its start-up counts in the budget. Unified Planning is not
    in the way: its reader refused some domains ENHSP reads (a predicate and a function of the same name)
    and its problem analysis, before ENHSP's clock, overran budgets on large tasks.
    """

    def __init__(self, params: str | None = None, name: str = "enhsp") -> None:
        self.params = params
        self.name = name

    def solve(self, task: Task, state: State, goal: Goal, timeout_s: float | Deadline) -> PlanResult:
        deadline = deadline_of(timeout_s)
        jar = enhsp_jar()
        missing = _enhsp_missing(jar)
        if missing is not None or jar is None:
            return PlanResult(PlanStatus.UNSOLVABLE, (), self.name, detail=missing or "no ENHSP jar")
        params = shlex.split(self.params if self.params is not None else ENHSP_DEFAULT_PARAMS)
        words = [
            "java",
            "-jar",
            str(jar),
            "-o",
            "{domain}",
            "-f",
            "{problem}",
            "-sp",
            "{plan}",
            "-npm",
            *params,
        ]
        return run_planner_command(self.name, words, task, state, goal, deadline)
