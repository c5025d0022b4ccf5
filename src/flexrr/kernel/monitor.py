"""Kernel monitoring (Def. 17 of the thesis): classify a plan at step i from Sⁱ and Kⁱ, without simulating it.

* valid: Sⁱ satisfies Kⁱ_prop and Kⁱ_num;
* partially valid: Sⁱ satisfies Kⁱ_prop but not Kⁱ_num;
* invalid: Sⁱ does not satisfy Kⁱ_prop.

This agrees with the predictor (:func:`flexrr.simulate.predict.predict`,
Def. 10) on every state: the propositional part of a plan's run does not
depend on modalities or numbers (the predictor simulates it on after a
numeric failure), so a propositional precondition fails or the
propositional goal is missed exactly when Sⁱ ⊭ Kⁱ_prop; and when it holds,
every numeric precondition, every effect's value and the numeric goal hold
exactly when Sⁱ ⊨ Kⁱ_num (Prop. 5, Theorem 6). A check costs one subset test
and the evaluation of Kⁱ's comparisons, whatever the plan's length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flexrr.kernel.kernel import Comparison, KernelSet
from flexrr.simulate.predict import Status
from flexrr.task.expr import NumExpr
from flexrr.task.task import State


def classify(kernels: KernelSet, state: State, step: int) -> Status:
    """The plan's status at ``step`` from the observed ``state`` (Def. 17)."""
    kernel = kernels.kernels[step]
    if not kernel.prop.holds(state.atoms):
        return Status.INVALID
    if not kernel.num.holds(state.values, kernels.task.tolerance):
        return Status.PARTIALLY_VALID
    return Status.VALID


@dataclass(frozen=True, slots=True)
class KernelCheck:
    """Which parts of Kⁱ a state fails: what :func:`check` reports (the status is :func:`classify`'s)."""

    step: int
    status: Status
    missing: tuple[int, ...]  # atoms Kⁱ needs that are false
    unwanted: tuple[int, ...]  # atoms Kⁱ needs false that are true
    failing: tuple[Comparison, ...]
    undefined: tuple[int, ...]  # fluents Kⁱ needs defined that are not
    undefined_exprs: tuple[NumExpr, ...]
    impossible: str | None  # why no state satisfies Kⁱ

    @property
    def satisfied(self) -> bool:
        return self.status is Status.VALID


def check(kernels: KernelSet, state: State, step: int) -> KernelCheck:
    """Every condition of Kⁱ that ``state`` fails (slower than :func:`classify`: it does not stop at the first)."""
    kernel = kernels.kernels[step]
    tol = kernels.task.tolerance
    prop, num = kernel.prop, kernel.num
    missing = tuple(sorted(prop.pos - state.atoms))
    unwanted = tuple(sorted(prop.neg & state.atoms))
    values = state.values
    undefined = tuple(f for f in num.defined if math.isnan(values[f]))
    undefined_exprs = tuple(e for e in num.defined_exprs if math.isnan(e.evaluate(values)))
    failing = tuple(c for c in num.comparisons if not c.holds(values, tol))
    return KernelCheck(
        step,
        classify(kernels, state, step),
        missing,
        unwanted,
        failing,
        undefined,
        undefined_exprs,
        kernel.impossible,
    )
