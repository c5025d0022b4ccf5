"""Lookaheads: the relaxed plan applied in the real state as far as it goes, one more successor for search.

:func:`lookahead` is YAHSP's (Vidal 2004): the relaxed plan's operators in order, a missing atom repaired by
an operator that adds it. :func:`walk` is its numeric counterpart for tasks whose conditions are on
numbers (a position, a load carried): each operator of the relaxed plan is a subgoal, its failing numeric
preconditions are brought closer by operators that move them and break none of its conditions that
hold, and an operator that no applicable one brings closer is reached through one of its achievers.
"""

from __future__ import annotations

from collections.abc import Sequence

from flexrr.deadline import Deadline
from flexrr.plan.heuristic import PlanningGoal
from flexrr.plan.relaxed import Operator, RelaxedTask
from flexrr.plan.step import applicable, successor, variant
from flexrr.task import expr as x
from flexrr.task.task import State


def lookahead(
    relaxed: RelaxedTask,
    state: State,
    plan: Sequence[Operator],
    costs: Sequence[float] | None,
    tol: float,
    by_state: bool = False,
) -> tuple[list[Operator], State]:
    """Apply the relaxed plan as far as it goes (YAHSP's lookahead, Vidal 2004).

    Repeatedly the first operator of the relaxed plan that is applicable
    (in some modality) is applied and struck off; when none is, an
    applicable operator that adds a missing precondition of the first
    blocked one is applied instead (the cheapest); the walk stops when
    neither helps, or when it would revisit a set of atoms (``by_state``: a
    state, for the numeric tasks whose atoms seldom change; ``plan`` then
    lists an operator once per repetition the relaxed plan counts).
    """
    todo = list(plan)
    current = state
    steps: list[Operator] = []
    seen: set[object] = {state if by_state else state.atoms}
    limit = 2 * len(todo) + 4
    while todo and len(steps) < limit:
        chosen: Operator | None = None
        for k, op in enumerate(todo):
            chosen = variant(relaxed, op, current)
            if chosen is not None:
                del todo[k]
                break
        if chosen is None:
            chosen = _repair(relaxed, todo, current, costs)
            if chosen is None:
                break
        nxt = successor(current, chosen, tol)
        mark = nxt if by_state else nxt.atoms
        if mark in seen:
            break
        seen.add(mark)
        steps.append(chosen)
        current = nxt
    return steps, current


def _repair(
    relaxed: RelaxedTask, todo: Sequence[Operator], state: State, costs: Sequence[float] | None
) -> Operator | None:
    """The cheapest applicable operator adding a missing atom precondition of the first blocked operator."""
    for op in todo:
        missing = op.action.pre_pos - state.atoms
        if not missing:
            continue
        best: Operator | None = None
        for candidate in applicable(relaxed, state):
            action = candidate.action
            if not action.add & missing or action.delete & state.atoms & op.action.pre_pos:
                continue  # adds none of them, or undoes a precondition already there
            if best is None or (costs is not None and costs[candidate.index] < costs[best.index]):
                best = candidate
        if best is not None:
            return best
    return None


#: A walk stops after this many steps (each unit of a resource carried may need a round trip).
WALK_LIMIT = 2000
#: How deep the walk looks for an achiever of an achiever (the load before the pour, the tap before the load).
WALK_DEPTH = 2


def walk(
    relaxed: RelaxedTask,
    state: State,
    goal: PlanningGoal,
    plan: Sequence[Operator],
    repetitions: Sequence[int],
    tol: float,
    clock: Deadline,
) -> tuple[list[Operator], State]:
    """Apply the relaxed plan's goal achievers, each as often as it repeats, reaching their preconditions.

    The targets are the operators of the relaxed plan that add a goal atom or raise a goal condition, in
    the plan's order. While a target is not applicable, one step brings it closer (:func:`_closer`); the
    walk moves on to the next target when no step does, and stops on a state it has seen or after
    :data:`WALK_LIMIT` steps, or once ``clock`` has expired (checked every 64 steps). Every step is
    applicable where it is taken, so the walk is a real path.
    """
    raising = {g for f in goal.forms for g, _ in relaxed.achievers(f)}
    goal_atoms = set(goal.atoms)
    current = state
    steps: list[Operator] = []
    seen: set[State] = {state}
    for op, reps in zip(plan, repetitions, strict=True):
        if relaxed.group_of[op.index] not in raising and not goal_atoms.intersection(op.add):
            continue
        done = 0
        while done < reps and len(steps) < WALK_LIMIT:
            if (len(steps) & 63) == 63 and clock.expired():
                return steps, current
            chosen = variant(relaxed, op, current)
            if chosen is not None:
                done += 1
            else:
                chosen = _closer(relaxed, op, current, reps - done, WALK_DEPTH)
                if chosen is None:
                    break
            nxt = successor(current, chosen, tol)
            if nxt in seen:
                break
            seen.add(nxt)
            steps.append(chosen)
            current = nxt
    return steps, current


def _own_change(relaxed: RelaxedTask, op: Operator, form: int) -> float:
    """How much one application of ``op`` moves the linear form ``form`` by its constant increments."""
    expr = relaxed.forms[form][0]
    if not isinstance(expr, x.Linear) or not op.increments:
        return 0.0
    weights = dict(expr.terms)
    return sum(weights.get(f, 0.0) * k for f, k in op.increments)


def _closer(
    relaxed: RelaxedTask, target: Operator, state: State, remaining: int, depth: int
) -> Operator | None:
    """An applicable operator that brings the blocked ``target`` closer to applicable, or None.

    In this order: one that adds a missing atom of it (deleting none it needs); one that stocks up a
    condition that holds but that ``remaining`` applications of the target would use up (loading what
    it pours); the one that most lowers what its failing numeric conditions need, breaking none that
    hold; else, ``depth`` permitting, a step towards an operator that raises a failing condition (its
    achiever, itself reached the same way).
    """
    atoms = state.atoms
    missing = target.action.pre_pos - atoms
    if missing:
        for c in applicable(relaxed, state):
            if c.action.add & missing and not c.action.delete & atoms & target.action.pre_pos:
                return c
        return None
    needs = relaxed.form_needs
    values = state.values
    failing: list[tuple[int, float]] = []
    holding: list[int] = []
    short: list[tuple[int, float]] = []
    for f in target.pre_conds:
        n = needs[f](values)
        if n > 0:
            failing.append((f, n))
            continue
        holding.append(f)
        use = -_own_change(relaxed, target, f) * (remaining - 1)
        if use > 0 and n + use > 0:
            short.append((f, n + use))
    improving: list[tuple[Operator, Sequence[float], float]] = []
    improved: set[int] = set()
    for c in applicable(relaxed, state):
        after = c.effects(values) if c.modality.effects else values
        if any(needs[f](after) > 0 for f in holding):
            continue  # breaks a condition of the target that holds
        if short and any(needs[f](after) < needs[f](values) for f, _ in short):
            return c
        gain = 0.0
        for f, n in failing:
            if needs[f](after) < n:
                improved.add(f)
                gain += n - max(0.0, needs[f](after))
        if gain > 0:
            improving.append((c, after, gain))
    best = _keeping(improving)
    # a condition no step improves from here is reached first, through its achievers (the load before
    # the walk to the plant): improving the others first would only be undone on the way
    blocked = [f for f, _ in failing if f not in improved]
    if not blocked or depth <= 0:
        return best
    return _via_achievers(relaxed, target, state, blocked, depth) or best


def _keeping(improving: Sequence[tuple[Operator, Sequence[float], float]]) -> Operator | None:
    """Of the improving steps (with the values after and the gain), the one after which most of the others
    stay applicable, then the one that gains most: load at the tap before walking away from it."""
    best: Operator | None = None
    best_key = (-1, 0.0)
    for c, after, gain in improving:
        kept = sum(1 for o, _, _ in improving if o is not c and o.holds(after))
        if (kept, gain) > best_key:
            best, best_key = c, (kept, gain)
    return best


def _via_achievers(
    relaxed: RelaxedTask, target: Operator, state: State, blocked: Sequence[int], depth: int
) -> Operator | None:
    """A step towards (or the application of) an operator whose constant increments raise a form of
    ``blocked``, the first found."""
    for f in blocked:
        for group, _ in relaxed.achievers(f):
            for op in relaxed.members_of(group):
                if op is target:
                    continue
                found = variant(relaxed, op, state)
                if found is None:
                    found = _closer(relaxed, op, state, 1, depth - 1)
                if found is not None:
                    return found
    return None
