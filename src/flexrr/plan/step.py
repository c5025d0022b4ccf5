"""One step of search in the real state: the operators applicable in a state, and the state after one.

Kept apart from :mod:`flexrr.plan.search` so that the lookaheads (:mod:`flexrr.plan.lookahead`), action
elimination and plan-then-allocate step through states the way search does.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

from flexrr.plan.relaxed import Operator, RelaxedTask
from flexrr.simulate.apply import apply, fired
from flexrr.task import expr as x
from flexrr.task.task import DEFAULT_TOLERANCE, GroundAction, State


def applicable(relaxed: RelaxedTask, state: State) -> Iterator[Operator]:
    """The operators applicable in ``state`` (propositional and numeric preconditions)."""
    atoms = state.atoms
    values = state.values
    defined = not any(map(math.isnan, values))
    total = relaxed.total_effects
    candidates: list[Operator] = list(relaxed.no_atom_pre)
    by_atom = relaxed.by_atom
    for a in atoms:
        bucket = by_atom.get(a)
        if bucket:
            candidates.extend(bucket)
    for op in candidates:
        action = op.action
        if (action.pre_pos and not action.pre_pos <= atoms) or (action.pre_neg and action.pre_neg & atoms):
            continue
        if not op.holds(values):  # the modality's numeric preconditions, compiled with the task's tolerance
            continue
        if action.conditional and _conditional_undefined(relaxed, state, action):
            continue
        if defined and total[op.index]:
            yield op
            continue
        if op.modality.effects and any(x.effect_undefined(e, values) for e in op.modality.effects):
            continue
        yield op


def _conditional_undefined(relaxed: RelaxedTask, state: State, action: GroundAction) -> bool:
    """A conditional effect that fires in ``state`` cannot be applied (PDDL 2.1: the action cannot run)."""
    for effect in fired(relaxed.task, state, action):
        if effect.undefined or any(x.effect_undefined(e, state.values) for e in effect.effects):
            return True
    return False


def successor(state: State, op: Operator, tol: float = DEFAULT_TOLERANCE) -> State:
    """The state after ``op`` (conditional effects fire by their condition compared with ``tol``)."""
    if op.action.conditional:
        return apply(state, op.action, op.modality, tol)
    action = op.action
    atoms = (state.atoms - action.delete) | action.add if action.delete or action.add else state.atoms
    if not op.modality.effects:
        return State(atoms, state.values)
    return State(atoms, op.effects(state.values))


def variant(relaxed: RelaxedTask, op: Operator, state: State) -> Operator | None:
    """``op`` if it is applicable in ``state``, else another applicable modality of its action, else None."""
    action = op.action
    if not action.pre_pos <= state.atoms or action.pre_neg & state.atoms:
        return None
    values = state.values
    for candidate in (op, *relaxed.modalities_of[id(action)]):
        if candidate.holds(values):  # compiled with the task's tolerance
            return candidate
    return None
