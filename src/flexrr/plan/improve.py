"""Plan post-processing: greedy action elimination (Nakhost & Müller, ICAPS 2010).

A plan found by greedy search often carries steps the goal does not need (a
transmission after every picture where one at the end would do, a refuel
before a tank that lasts). Removing step i, and with it every later step
that is no longer applicable, keeps the plan valid surprisingly often, and
every such removal spends less of every budget. Only the search's own
semantics are used: propositional and numeric preconditions of the steps
kept, in their modalities, and the goal at the end.

A step whose effects a later one undoes (an increment of a counter and a
decrement of it) survives that, since dropping it alone changes every later
state; :func:`cancel_pairs` drops the two together where the steps between
still apply (IPC-2023 counters: plans from the pruned search climb and
descend counters in turn).
"""

from __future__ import annotations

import math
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


def _undoes(later: Operator, op: Operator) -> bool:
    """Whether ``later``'s effects exactly undo ``op``'s: constant increments that cancel, atoms swapped."""
    if not op.increments or op.complex_targets or later.complex_targets:
        return False
    if op.action.conditional or later.action.conditional:
        return False
    if set(op.add) != set(later.action.delete) or set(later.add) != set(op.action.delete):
        return False
    mine = dict(op.increments)
    theirs = dict(later.increments)
    return mine.keys() == theirs.keys() and all(abs(k + theirs[f]) <= 1e-12 for f, k in mine.items())


def _same(a: State, b: State, tol: float) -> bool:
    return a.atoms == b.atoms and all(
        math.isclose(x, y, rel_tol=1e-12, abs_tol=tol) for x, y in zip(a.values, b.values, strict=True)
    )


def cancel_pairs(
    ops: Sequence[Operator], start: State, tol: float, deadline: Deadline | None = None
) -> list[Operator]:
    """Drop each step with the nearest later step that undoes it, where the steps between still apply.

    Past the pair every state is as before (checked), so the rest of the
    plan, and the goal, hold as they did. One sweep, O(n²) successor
    computations at most; with a ``deadline``, the plan as shortened so far
    once it has passed.
    """
    plan = list(ops)
    states = [start]
    for op in plan:
        states.append(successor(states[-1], op, tol))
    i = 0
    while i < len(plan):
        if deadline is not None and deadline.expired():
            break
        j = next((k for k in range(i + 1, len(plan)) if _undoes(plan[k], plan[i])), None)
        between = None if j is None else _replayed(plan[i + 1 : j], states[i], states[j + 1], tol)
        if j is None or between is None:
            i += 1
            continue
        plan = plan[:i] + plan[i + 1 : j] + plan[j + 1 :]
        # the last state between is (checked to be) the one after the pair, kept from before
        states = (
            states[: i + 1] + between[:-1] + states[j + 1 :] if between else states[: i + 1] + states[j + 2 :]
        )
    return plan


def _replayed(steps: Sequence[Operator], before: State, after: State, tol: float) -> list[State] | None:
    """The states after each of ``steps`` from ``before``, if all apply and the last (or ``before``) is ``after``."""
    state = before
    seen: list[State] = []
    for op in steps:
        if not _applicable(op, state, tol):
            return None
        seen.append(state := successor(state, op, tol))
    return seen if _same(state, after, tol) else None
