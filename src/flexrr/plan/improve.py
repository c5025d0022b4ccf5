"""Plan post-processing: greedy action elimination (Nakhost & Müller, ICAPS 2010).

A plan found by greedy search often carries steps the goal does not need (a
transmission after every picture where one at the end would do, a refuel
before a tank that lasts). Removing step i, and with it every later step
that is no longer applicable, keeps the plan valid surprisingly often, and
every such removal spends less of every budget. Only the search's own
semantics are used: propositional and numeric preconditions of the steps
kept, in their modalities, and the goal at the end.
"""

from __future__ import annotations

from collections.abc import Sequence

from flexrr.deadline import Deadline
from flexrr.plan.heuristic import PlanningGoal
from flexrr.plan.relaxed import Operator
from flexrr.plan.search import is_goal
from flexrr.plan.step import successor
from flexrr.task.expr import effect_undefined
from flexrr.task.task import State


def _applicable(op: Operator, state: State, tol: float) -> bool:
    action = op.action
    if not action.pre_pos <= state.atoms or action.pre_neg & state.atoms:
        return False
    if action.clauses and not all(c.holds(state.atoms, state.values, tol) for c in action.clauses):
        return False
    if not all(c.holds(state.values, tol) for c in op.modality.preconditions):
        return False
    return not any(effect_undefined(e, state.values) for e in op.modality.effects)


def _without(
    ops: Sequence[Operator], i: int, before: State, goal: PlanningGoal, tol: float
) -> list[Operator] | None:
    """The plan without step ``i`` and the later steps that become inapplicable, if it still reaches the goal."""
    kept = list(ops[:i])
    state = before
    for op in ops[i + 1 :]:
        if _applicable(op, state, tol):
            kept.append(op)
            state = successor(state, op, tol)
    return kept if is_goal(goal, state, tol) else None


def eliminate(
    ops: Sequence[Operator],
    start: State,
    goal: PlanningGoal,
    tol: float,
    deadline: Deadline | None = None,
) -> list[Operator]:
    """Action elimination: sweep the plan, dropping each step (and what then fails) that the goal can spare.

    Earlier steps are tried first, so of several interchangeable steps (a
    transmission after each picture) the last one stays. Sweeps repeat
    until one removes nothing; each costs O(n²) successor computations.
    With a ``deadline``, the plan as shortened so far once it has passed
    (every intermediate plan reaches the goal).
    """
    plan = list(ops)
    changed = True
    while changed:
        changed = False
        i = 0
        state = start
        while i < len(plan):
            if deadline is not None and deadline.expired():
                return plan
            shorter = _without(plan, i, state, goal, tol)
            if shorter is not None:
                plan = shorter
                changed = True
                continue  # the state before step i is unchanged: try the step now at i
            state = successor(state, plan[i], tol)
            i += 1
    return plan
