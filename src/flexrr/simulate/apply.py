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

from flexrr.task.expr import EffectOp, NumCondition, NumEffect, apply_effects
from flexrr.task.task import (
    DEFAULT_TOLERANCE,
    Clause,
    GroundAction,
    GroundConditional,
    GroundModality,
    State,
    Task,
)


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
    for clause in action.clauses:
        if not clause.holds_atoms(atoms):
            return Violation("propositional", clause.text)
    return None


def fired(task: Task, state: State, action: GroundAction) -> tuple[GroundConditional, ...]:
    """The conditional effects of ``action`` whose condition holds in ``state`` (the state before it)."""
    atoms, values, tol = state.atoms, state.values, task.tolerance
    return tuple(c for c in action.conditional if c.fires(atoms, values, tol))


def _clause_violation(task: Task, state: State, clauses: tuple[Clause, ...]) -> Violation | None:
    """The first clause no alternative of which holds (their atoms hold: the numeric part fails)."""
    for clause in clauses:
        if not clause.holds(state.atoms, state.values, task.tolerance):
            undefined: set[int] = set()
            for option in clause.options:
                for cond in option.numeric:
                    undefined |= cond.expr.fluents()
            names = _undefined_read(task, state, frozenset(undefined))
            return Violation("undefined" if names else "numeric", clause.text, names)
    return None


def _effect_violation(task: Task, state: State, effects: tuple[NumEffect, ...]) -> Violation | None:
    values = state.values
    for eff in effects:
        if eff.op != EffectOp.ASSIGN and math.isnan(values[eff.target]):
            return Violation("undefined", eff.text, (task.fluents[eff.target],))
        value = eff.expr.evaluate(values)
        if math.isnan(value):
            return Violation("undefined", eff.text, _undefined_read(task, state, eff.expr.fluents()))
        if value == 0.0 and eff.op == EffectOp.SCALE_DOWN:
            return Violation("numeric", f"{eff.text} divides by zero")
    return None


def numeric_violation(
    task: Task, state: State, modality: GroundModality, action: GroundAction | None = None
) -> Violation | None:
    """The first numeric precondition of ``modality`` that fails in ``state``, or an undefined read.

    With ``action``, also the numeric part of its disjunctive preconditions and the effects of its
    conditional effects that fire (the propositional part is assumed to hold).
    """
    if modality.blocked:
        reason = modality.blocked[0]
        return Violation("undefined" if "undefined" in reason else "numeric", reason)
    values = state.values
    tol = task.tolerance
    for cond in modality.preconditions:
        if not cond.holds(values, tol):
            return _condition_violation(task, state, cond)
    if action is not None and action.clauses:
        violation = _clause_violation(task, state, action.clauses)
        if violation is not None:
            return violation
    found = _effect_violation(task, state, modality.effects)
    if found is not None or action is None or not action.conditional:
        return found
    for effect in fired(task, state, action):
        if effect.undefined:
            return Violation("undefined", effect.text, effect.undefined)
        found = _effect_violation(task, state, effect.effects)
        if found is not None:
            return found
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
        and numeric_violation(task, state, modality, action) is None
    )


def applicable_modalities(task: Task, state: State, action: GroundAction) -> tuple[GroundModality, ...]:
    """The modalities of ``action`` applicable in ``state`` (empty if its propositional part fails)."""
    if propositional_violation(task, state, action) is not None:
        return ()
    return tuple(m for m in action.modalities if numeric_violation(task, state, m, action) is None)


def apply(
    state: State, action: GroundAction, modality: GroundModality, tolerance: float | None = None
) -> State:
    """The state after ``action`` in ``modality`` (no applicability check; see :func:`is_applicable`).

    Conditional effects fire when their condition holds before the action (compared with
    ``tolerance``, by default :data:`~flexrr.task.task.DEFAULT_TOLERANCE`): every delete is
    applied before every add, every right-hand side reads the state before the action.
    """
    if action.conditional:
        return _apply_conditional(
            state, action, modality, DEFAULT_TOLERANCE if tolerance is None else tolerance
        )
    atoms = (state.atoms - action.delete) | action.add
    if not modality.effects:
        return State(atoms, state.values)
    return State(atoms, tuple(apply_effects(state.values, modality.effects)))


def _apply_conditional(state: State, action: GroundAction, modality: GroundModality, tol: float) -> State:
    on = [c for c in action.conditional if c.fires(state.atoms, state.values, tol)]
    delete = action.delete.union(*(c.delete for c in on))
    add = action.add.union(*(c.add for c in on))
    effects = (*modality.effects, *(e for c in on for e in c.effects))
    atoms = (state.atoms - delete) | add
    return State(atoms, tuple(apply_effects(state.values, effects)) if effects else state.values)


def goal_violation(task: Task, state: State) -> Violation | None:
    """The first goal condition that ``state`` violates: propositional first, then numeric."""
    goal = task.goal
    if goal.blocked:
        return Violation("propositional", goal.blocked[0])
    if not goal.pos <= state.atoms:
        return Violation("propositional", task.atoms[min(goal.pos - state.atoms)])
    if goal.neg & state.atoms:
        return Violation("propositional", f"(not {task.atoms[min(goal.neg & state.atoms)]})")
    for clause in goal.clauses:
        if not clause.holds_atoms(state.atoms):
            return Violation("propositional", clause.text)
    for cond in goal.numeric:
        if not cond.holds(state.values, task.tolerance):
            return _condition_violation(task, state, cond)
    return _clause_violation(task, state, goal.clauses)
