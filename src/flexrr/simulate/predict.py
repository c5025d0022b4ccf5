"""The predictor (§4.3, §6.3): simulate the rest of a plan and classify it (Def. 10).

From the observed state Sⁱ before step i, the remaining steps are simulated
with their current modalities. A failed propositional precondition, or a
propositional goal not reached, makes the plan **invalid**. If the
propositional part holds but a numeric precondition or the numeric goal
fails, the plan is **partially valid**: it could be repaired by changing
modalities. Otherwise it is **valid**.

After a numeric precondition fails, simulation goes on for the
propositional part (to tell partially valid from invalid); numeric values go
on as the effects would make them, which is what the report shows.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from flexrr.simulate.apply import apply, goal_violation, numeric_violation, propositional_violation
from flexrr.task.expr import EffectOp, apply_effect
from flexrr.task.plan import Plan, Step
from flexrr.task.task import State, Task


class Status(Enum):
    VALID = "valid"
    PARTIALLY_VALID = "partially-valid"
    INVALID = "invalid"


@dataclass(frozen=True, slots=True)
class Failure:
    """Where and why a plan is not valid. ``step`` is None for the goal."""

    step: int | None
    action: str | None
    kind: str  # "propositional" | "numeric" | "undefined"
    condition: str
    undefined: tuple[str, ...] = ()

    def describe(self) -> str:
        where = "the goal" if self.step is None else f"step {self.step} {self.action}"
        if self.kind == "undefined":
            extra = f" (undefined: {', '.join(self.undefined)})" if self.undefined else ""
            return f"{where}: {self.condition} cannot be evaluated{extra}"
        what = "propositional" if self.kind == "propositional" else "numeric"
        return f"{where}: {what} condition {self.condition} does not hold"

    def as_json(self) -> dict[str, object]:
        return {
            "step": self.step,
            "action": self.action,
            "kind": self.kind,
            "condition": self.condition,
            "undefined": list(self.undefined),
        }


@dataclass(frozen=True, slots=True)
class Prediction:
    """The predicted outcome of running the plan from step ``start``."""

    status: Status
    failure: Failure | None
    final_state: State
    trace: tuple[State, ...] | None
    start: int

    @property
    def valid(self) -> bool:
        return self.status is Status.VALID


def predict(
    task: Task, plan: Plan, state: State | None = None, start: int = 0, trace: bool = False
) -> Prediction:
    """Simulate ``plan[start:]`` from ``state`` (default: the initial state) and classify it."""
    if not 0 <= start <= len(plan):
        raise ValueError(f"step {start} is outside the plan (0..{len(plan)})")
    current = task.init if state is None else state
    states: list[State] | None = [current] if trace else None
    numeric_failure: Failure | None = None
    # The hot loop works on private mutable copies: the set of true atoms and the list of
    # values, both updated in place (deletes before adds, so an atom added and deleted stays
    # true; every effect's right-hand side read before any is written, as in apply_effects).
    # A State is built only for the trace, a failure, and the end.
    atoms = set(current.atoms)
    values = list(current.values)
    check = True  # numeric conditions are checked until the first numeric failure
    for index in range(start, len(plan)):
        step = plan[index]
        action = step.action
        if (
            action.blocked
            or not action.pre_pos <= atoms
            or not atoms.isdisjoint(action.pre_neg)
            or (action.clauses and not all(c.holds_atoms(atoms) for c in action.clauses))
        ):
            if states is None:
                current = State(frozenset(atoms), tuple(values))
            violation = propositional_violation(task, current, action)
            assert violation is not None
            failure = Failure(index, step.text(), violation.kind, violation.condition)
            return Prediction(
                Status.INVALID, failure, current, tuple(states) if states is not None else None, start
            )
        if action.clauses or action.conditional:  # the general (slower) path
            found = _compound_step(task, atoms, values, index, step, check)
            if check:
                numeric_failure = found
                check = found is None
        else:
            if check:
                numeric_failure = _numeric_step(task, atoms, values, index, step, check)
                check = numeric_failure is None
            else:
                _numeric_step(task, atoms, values, index, step, check)
            if action.delete:
                atoms.difference_update(action.delete)
            if action.add:
                atoms.update(action.add)
        if states is not None:
            current = State(frozenset(atoms), tuple(values))
            states.append(current)
    if states is None:
        current = State(frozenset(atoms), tuple(values))
    return _classified(task, current, numeric_failure, tuple(states) if states is not None else None, start)


def _numeric_step(
    task: Task, atoms: set[int], values: list[float], index: int, step: Step, check: bool
) -> Failure | None:
    """Apply the step's effects to ``values`` in place; with ``check``, why its numeric part fails (None: it holds)."""
    modality = step.modality
    tol = task.tolerance
    failure: Failure | None = None
    # Numeric part: ``ok`` is the inline form of ``numeric_violation(...) is None`` (a
    # precondition fails, an effect reads an undefined value, changes an undefined fluent other
    # than by assign, or scales down by zero); the slow path says why.
    # Every right-hand side is read before any effect is applied.
    ok = True
    if check:
        if modality.blocked:
            ok = False
        else:
            for cond in modality.preconditions:
                if not cond.holds(values, tol):
                    ok = False
                    break
    effects = modality.effects
    if len(effects) == 1:  # the common case, without a list of right-hand sides
        effect = effects[0]
        r = effect.expr.evaluate(values)
        if check and (not ok or _unsound(effect.op, values[effect.target], r)):
            failure = _numeric_failure(task, atoms, values, index, step)
        apply_effect(values, effect.op, effect.target, r)
    else:
        rhs = [e.expr.evaluate(values) for e in effects]
        if check and ok:
            for e, r in zip(effects, rhs, strict=True):
                if _unsound(e.op, values[e.target], r):
                    ok = False
                    break
        if check and not ok:
            failure = _numeric_failure(task, atoms, values, index, step)
        for e, r in zip(effects, rhs, strict=True):
            apply_effect(values, e.op, e.target, r)
    return failure


def _compound_step(
    task: Task, atoms: set[int], values: list[float], index: int, step: Step, check: bool
) -> Failure | None:
    """A step with disjunctive preconditions or conditional effects: applied to ``atoms`` and ``values`` in
    place; with ``check``, why its numeric part fails (its propositional part holds)."""
    state = State(frozenset(atoms), tuple(values))
    failure: Failure | None = None
    if check:
        violation = numeric_violation(task, state, step.modality, step.action)
        if violation is not None:
            failure = Failure(index, step.text(), violation.kind, violation.condition, violation.undefined)
    after = apply(state, step.action, step.modality, task.tolerance)
    atoms.clear()
    atoms.update(after.atoms)
    values[:] = after.values
    return failure


def _classified(
    task: Task,
    current: State,
    numeric_failure: Failure | None,
    final_trace: tuple[State, ...] | None,
    start: int,
) -> Prediction:
    """The status at the end: the goal's propositional part, then a numeric failure, then the numeric goal."""
    violation = goal_violation(task, current)
    if violation is not None and violation.kind == "propositional":
        return Prediction(
            Status.INVALID,
            Failure(None, None, "propositional", violation.condition),
            current,
            final_trace,
            start,
        )
    if numeric_failure is not None:
        return Prediction(Status.PARTIALLY_VALID, numeric_failure, current, final_trace, start)
    if violation is not None:
        return Prediction(
            Status.PARTIALLY_VALID,
            Failure(None, None, violation.kind, violation.condition, violation.undefined),
            current,
            final_trace,
            start,
        )
    return Prediction(Status.VALID, None, current, final_trace, start)


def _numeric_failure(
    task: Task, atoms: set[int], values: list[float], index: int, step: Step
) -> Failure | None:
    """The numeric failure of ``step`` in the state before it (slow path, rare)."""
    violation = numeric_violation(task, State(frozenset(atoms), tuple(values)), step.modality, step.action)
    if violation is None:
        return None
    return Failure(index, step.text(), violation.kind, violation.condition, violation.undefined)


def _unsound(op: str, old: float, r: float) -> bool:
    """An effect that makes its action inapplicable: an undefined right-hand side ``r``, a change other
    than ``assign`` of an undefined ``old`` value, or a scale-down by zero (``x != x``: nan)."""
    return r != r or (old != old and op != EffectOp.ASSIGN) or (r == 0.0 and op == EffectOp.SCALE_DOWN)


def predicted_trace(task: Task, plan: Plan, state: State | None = None, start: int = 0) -> tuple[State, ...]:
    """The states :func:`predict` passes through from ``start`` (``state`` first, then one per step)."""
    trace = predict(task, plan, state, start, trace=True).trace
    assert trace is not None
    return trace


def rss_of_changes(values: Sequence[float | None]) -> float:
    """sqrt(Σ δ²) over the changes δ between consecutive defined values (pairs with an undefined one skipped)."""
    return math.sqrt(
        sum((b - a) ** 2 for a, b in itertools.pairwise(values) if a is not None and b is not None)
    )


def goal_fluents(task: Task) -> list[str]:
    """The dynamic fluents the numeric goal reads, in id order (what the report shows)."""
    ids: set[int] = set()
    for cond in (*task.goal.numeric, *(c for cl in task.goal.clauses for o in cl.options for c in o.numeric)):
        ids |= cond.expr.fluents()
    return [task.fluents[i] for i in sorted(ids)]


def defined(value: float) -> float | None:
    return None if math.isnan(value) else value
