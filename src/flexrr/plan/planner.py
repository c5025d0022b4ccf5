"""The built-in planner: plan from any state to any goal, returning MMA steps (Alg. 5's mod_of).

Search runs over operators (ground action × modality), so a plan comes back
with its modalities directly. What is optimised: nothing is guaranteed; plan
length is the search cost, the problem's ``:metric`` is not used (a greedy
search returns the first plan it finds). Configurations: ``gbfs`` (lazy
greedy best-first with helpful actions, the default), ``wastar`` (weighted
A*, w = 2, eager), ``astar`` (w = 1 with h_add, not admissible).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from flexrr.plan.heuristic import NumericRelaxation, planning_goal
from flexrr.plan.relaxed import RelaxedTask
from flexrr.plan.search import SearchResult, SearchStatus, best_first, greedy, weighted
from flexrr.task.plan import Plan, Step
from flexrr.task.task import Goal, State, Task


class PlanStatus(Enum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"


@dataclass(frozen=True, slots=True)
class PlanResult:
    status: PlanStatus
    plan: Plan
    planner: str
    expanded: int = 0
    generated: int = 0
    evaluated: int = 0
    time_s: float = 0.0
    detail: str = ""


SEARCHES = ("gbfs", "wastar", "astar")
_RELAXED: dict[int, RelaxedTask] = {}


def relaxed_task(task: Task) -> RelaxedTask:
    """The planning view of ``task``, compiled once and cached while the task lives."""
    cached = _RELAXED.get(id(task))
    if cached is None or cached.task is not task:
        cached = RelaxedTask(task)
        if len(_RELAXED) > 8:
            _RELAXED.clear()
        _RELAXED[id(task)] = cached
    return cached


def plan(
    task: Task,
    state: State | None = None,
    goal: Goal | None = None,
    *,
    search: str = "gbfs",
    timeout_s: float = 60.0,
    max_nodes: int | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> PlanResult:
    """Find a plan from ``state`` (default: the initial state) to ``goal`` (default: the task's goal)."""
    if search not in SEARCHES:
        raise ValueError(f"unknown search '{search}' (known: {', '.join(SEARCHES)})")
    relaxed = relaxed_task(task)
    start = task.init if state is None else state
    target = planning_goal(relaxed, task.goal if goal is None else goal)
    wanted = task.goal if goal is None else goal
    if wanted.blocked:
        return PlanResult(
            PlanStatus.UNSOLVABLE, (), "builtin", detail=f"goal cannot hold: {wanted.blocked[0]}"
        )
    if search == "gbfs":
        # measured on IPC-2002 rovers/zenotravel: the consumption-aware variant alone or in alternation
        # solves fewer problems within 60 s than plain h_FF, so it is not the default
        heuristics = [NumericRelaxation(relaxed, target, "hff", consumption=False)]
        result = best_first(
            relaxed,
            start,
            target,
            heuristics,
            key=greedy,
            lazy=True,
            preferred=True,
            timeout_s=timeout_s,
            max_nodes=max_nodes,
            progress=progress,
        )
    elif search == "wastar":
        result = best_first(
            relaxed,
            start,
            target,
            NumericRelaxation(relaxed, target, "hff", consumption=False),
            key=weighted(2.0),
            lazy=False,
            preferred=False,
            timeout_s=timeout_s,
            max_nodes=max_nodes,
            progress=progress,
        )
    else:
        result = best_first(
            relaxed,
            start,
            target,
            NumericRelaxation(relaxed, target, "hadd"),
            key=weighted(1.0),
            lazy=False,
            preferred=False,
            timeout_s=timeout_s,
            max_nodes=max_nodes,
            progress=progress,
        )
    return _result(result, search)


def _result(result: SearchResult, search: str) -> PlanResult:
    status = {
        SearchStatus.SOLVED: PlanStatus.SOLVED,
        SearchStatus.UNSOLVABLE: PlanStatus.UNSOLVABLE,
        SearchStatus.TIMEOUT: PlanStatus.TIMEOUT,
    }[result.status]
    steps = tuple(Step(op.action, op.modality) for op in result.operators)
    return PlanResult(
        status, steps, f"builtin-{search}", result.expanded, result.generated, result.evaluated, result.time_s
    )
