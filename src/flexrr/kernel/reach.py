"""Which kernels the observed state can still reach: one relaxed exploration for all of them.

A kernel repair first drops the kernels that no plan can reach from Sⁱ. The
numeric relaxation of :mod:`flexrr.plan.heuristic` proves a dead end when it
cannot reach a goal's atoms or raise its failing conditions at all (a real
dead end: the relaxation only over-approximates what plans can do). What an
exploration reaches from a state does not depend on its goal, only where it
stops: explored once towards the union of the kernels' conditions, it tells
for every kernel at once whether it is relaxed-reachable — one exploration
instead of one heuristic evaluation (and its set-up) per kernel, and no
planner search is ever spent on a kernel it rules out.
"""

from __future__ import annotations

from collections.abc import Sequence

from flexrr.plan.heuristic import NumericRelaxation, PlanningGoal, planning_goal
from flexrr.plan.planner import relaxed_task
from flexrr.task.task import Goal, State, Task


def relaxed_reachable(task: Task, state: State, goals: Sequence[Goal]) -> tuple[bool, ...]:
    """For each goal, whether it is relaxed-reachable from ``state`` (False: a proven dead end)."""
    if not goals:
        return ()
    relaxed = relaxed_task(task)
    targets = [planning_goal(relaxed, g) for g in goals]
    union = PlanningGoal(
        tuple(sorted({a for t in targets for a in t.atoms})),
        (),
        tuple(sorted({f for t in targets for f in t.forms})),
        (),
    )
    run = NumericRelaxation(relaxed, union, "hadd").explore(state)
    return tuple(not goal.blocked and run.reached(t) for goal, t in zip(goals, targets, strict=True))
