"""Applicability and application of a ground action in a modality (Def. 5-7, §3.3.2).

PDDL 2.1 semantics: every numeric effect reads the state before the action;
an atom both added and deleted ends true; an undefined value read by a
condition or an effect makes the action inapplicable, and so does an
``increase``, ``decrease``, ``scale-up`` or ``scale-down`` of an undefined
fluent (only ``assign`` may give an undefined fluent a value) and a
``scale-down`` by zero (SPEC §3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flexrr.task.expr import EffectOp, NumCondition, apply_effects
from flexrr.task.task import GroundAction, GroundModality, State, Task


@dataclass(frozen=True, slots=True)
class Violation:
    """Why an action cannot run: ``kind`` is propositional, numeric or undefined; ``condition`` its text."""

    kind: str  # "propositional" | "numeric" | "undefined"
    condition: str
    undefined: tuple[str, ...] = ()


def _undefined_read(task: Task, state: State, cond_fluents: frozenset[int]) -> tuple[str, ...]:
    return tuple(task.fluents[f] for f in sorted(cond_fluents) if math.isnan(state.values[f]))


def propositional_violation(task: Task, state: State, action: GroundAction) -> Violation | None:
    """The first propositional precondition of ``action`` that ``state`` violates."""
    if action.blocked:
        return Violation("propositional", action.blocked[0])
    atoms = state.atoms
    if not action.pre_pos <= atoms:
        missing = min(action.pre_pos - atoms)
        return Violation("propositional", task.atoms[missing])
    if action.pre_neg & atoms:
        present = min(action.pre_neg & atoms)
        return Violation("propositional", f"(not {task.atoms[present]})")
    return None


def numeric_violation(task: Task, state: State, modality: GroundModality) -> Violation | None:
    """The first numeric precondition of ``modality`` that fails in ``state``, or an undefined read."""
    if modality.blocked:
        reason = modality.blocked[0]
        return Violation("undefined" if "undefined" in reason else "numeric", reason)
    values = state.values
    tol = task.tolerance
    for cond in modality.preconditions:
        if not cond.holds(values, tol):
            return _condition_violation(task, state, cond)
    for eff in modality.effects:
        if eff.op != EffectOp.ASSIGN and math.isnan(values[eff.target]):
            return Violation("undefined", eff.text, (task.fluents[eff.target],))
        value = eff.expr.evaluate(values)
        if math.isnan(value):
            return Violation("undefined", eff.text, _undefined_read(task, state, eff.expr.fluents()))
        if value == 0.0 and eff.op == EffectOp.SCALE_DOWN:
            return Violation("numeric", f"{eff.text} divides by zero")
    return None


def _condition_violation(task: Task, state: State, cond: NumCondition) -> Violation:
    undefined = _undefined_read(task, state, cond.expr.fluents())
    if undefined:
        return Violation("undefined", cond.text, undefined)
    return Violation("numeric", cond.text)


def is_applicable(task: Task, state: State, action: GroundAction, modality: GroundModality) -> bool:
    """Def. 5: the propositional part holds and the modality's numeric conditions hold."""
    return (
        propositional_violation(task, state, action) is None
        and numeric_violation(task, state, modality) is None
    )


def applicable_modalities(task: Task, state: State, action: GroundAction) -> tuple[GroundModality, ...]:
    """The modalities of ``action`` applicable in ``state`` (empty if its propositional part fails)."""
    if propositional_violation(task, state, action) is not None:
        return ()
    return tuple(m for m in action.modalities if numeric_violation(task, state, m) is None)


def apply(state: State, action: GroundAction, modality: GroundModality) -> State:
    """The state after ``action`` in ``modality`` (no applicability check; see :func:`is_applicable`)."""
    atoms = (state.atoms - action.delete) | action.add
    if not modality.effects:
        return State(atoms, state.values)
    return State(atoms, tuple(apply_effects(state.values, modality.effects)))


def goal_violation(task: Task, state: State) -> Violation | None:
    """The first goal condition that ``state`` violates: propositional first, then numeric."""
    goal = task.goal
    if goal.blocked:
        return Violation("propositional", goal.blocked[0])
    if not goal.pos <= state.atoms:
        return Violation("propositional", task.atoms[min(goal.pos - state.atoms)])
    if goal.neg & state.atoms:
        return Violation("propositional", f"(not {task.atoms[min(goal.neg & state.atoms)]})")
    for cond in goal.numeric:
        if not cond.holds(state.values, task.tolerance):
            return _condition_violation(task, state, cond)
    return None
