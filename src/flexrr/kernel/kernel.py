"""The kernel data types (Def. 15-16 of the thesis) and the test of a state against them.

A :class:`Kernel` Kⁱ of a plan π is the condition on the state Sⁱ before
step i under which the suffix πᵢ reaches the goal (Prop. 5). It has a
propositional part (Def. 15: atoms that must hold, atoms that must not) and a
numeric part (Def. 16: comparisons over the fluents). The numeric part also
carries what PDDL 2.1 needs besides comparisons: the fluents whose undefined
value (``nan``) would make some remaining action inapplicable, and the
expressions with a division whose value must be defined (a division by zero
makes the reading action inapplicable). Either part is *impossible* when no
state can satisfy it; it then carries the reason.

A :class:`KernelSet` holds K⁰ … Kⁿ of a plan of n steps; Kⁿ is the goal.
The kernels are built by :mod:`flexrr.kernel.regress`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from flexrr.task.expr import NumCondition, NumExpr, compare
from flexrr.task.plan import Plan
from flexrr.task.task import Goal, State, Task

OPERATORS = (">=", ">", "<=", "<", "=")


@dataclass(frozen=True, slots=True)
class Comparison:
    """``expr op 0`` over the state before a plan suffix: one condition of a numeric kernel.

    ``expr`` is in linear normal form (a :class:`~flexrr.task.expr.Linear`
    ``c0 + Σ cᵢ·xᵢ``) wherever regression keeps it linear, otherwise a
    :class:`~flexrr.task.expr.NonLinear` tree that is evaluated as it is.
    ``origin`` is the plan step whose numeric precondition this comparison
    regresses (``None``: the goal) and ``text`` that condition as written.
    The tolerance semantics are those of
    :class:`~flexrr.task.expr.NumCondition`; since regression substitutes
    expressions without rescaling them, the value tested here is the value
    the predictor tests after the steps before ``origin`` (up to rounding).
    """

    expr: NumExpr
    op: str
    origin: int | None
    text: str

    def __post_init__(self) -> None:
        if self.op not in OPERATORS:
            raise ValueError(f"unknown comparison operator {self.op!r} (known: {', '.join(OPERATORS)})")

    def holds(self, values: Sequence[float], tol: float) -> bool:
        """True when the comparison holds for ``values`` (false when it reads an undefined value)."""
        return compare(self.expr.evaluate(values), self.op, tol)

    def as_condition(self) -> NumCondition:
        """The same test as a task condition (what a planner's goal holds)."""
        return NumCondition(self.expr, self.op, self.text)


@dataclass(frozen=True, slots=True)
class PropKernel:
    """Kⁱ_prop (Def. 15): atoms that must be true (``pos``) and false (``neg``) in Sⁱ.

    ``impossible`` says why no state satisfies it (a needed atom that a step
    deletes, a forbidden atom a step adds, a blocked action or goal).
    """

    pos: frozenset[int]
    neg: frozenset[int]
    impossible: str | None = None

    def __post_init__(self) -> None:
        if self.impossible is None and not self.pos.isdisjoint(self.neg):
            raise ValueError("a satisfiable propositional kernel cannot require an atom both true and false")

    def holds(self, atoms: frozenset[int]) -> bool:
        return self.impossible is None and self.pos <= atoms and self.neg.isdisjoint(atoms)


@dataclass(frozen=True, slots=True)
class NumKernel:
    """Kⁱ_num (Def. 16): comparisons, fluents that must be defined, divisions that must be defined.

    ``defined`` are the fluent ids whose undefined value in Sⁱ makes some
    remaining step inapplicable or the goal false, sorted; ``defined_exprs``
    are expressions (each with a division by something that can be zero)
    that must evaluate to a number. ``impossible`` says why no state
    satisfies the kernel (a comparison that regression turned into a false
    constant, two contradictory bounds, a blocked modality).
    """

    comparisons: tuple[Comparison, ...]
    defined: tuple[int, ...] = ()
    defined_exprs: tuple[NumExpr, ...] = ()
    impossible: str | None = None

    def __post_init__(self) -> None:
        if list(self.defined) != sorted(set(self.defined)):
            raise ValueError("defined fluents must be sorted and distinct")

    def holds(self, values: Sequence[float], tol: float) -> bool:
        if self.impossible is not None:
            return False
        for f in self.defined:
            v = values[f]
            if v != v:  # nan
                return False
        for e in self.defined_exprs:
            if math.isnan(e.evaluate(values)):
                return False
        return all(c.holds(values, tol) for c in self.comparisons)


@dataclass(frozen=True, slots=True)
class Kernel:
    """Kⁱ = Kⁱ_prop ∪ Kⁱ_num, tested on the state Sⁱ before step i."""

    prop: PropKernel
    num: NumKernel

    def holds(self, state: State, tol: float) -> bool:
        """S ⊨ Kⁱ: by Prop. 5, the suffix πᵢ reaches the goal from ``state``."""
        return self.prop.holds(state.atoms) and self.num.holds(state.values, tol)

    @property
    def impossible(self) -> str | None:
        return self.prop.impossible or self.num.impossible

    def size(self) -> int:
        """How many tests a check makes at most: atoms, comparisons, definedness tests."""
        return (
            len(self.prop.pos)
            + len(self.prop.neg)
            + len(self.num.comparisons)
            + len(self.num.defined)
            + len(self.num.defined_exprs)
        )


@dataclass(frozen=True, eq=False)
class KernelSet:
    """K⁰ … Kⁿ of ``plan`` (with its modalities) for ``goal`` on ``task``; ``kernels[i]`` is Kⁱ."""

    task: Task
    plan: Plan
    goal: Goal
    kernels: tuple[Kernel, ...]

    def __post_init__(self) -> None:
        if len(self.kernels) != len(self.plan) + 1:
            raise ValueError(
                f"a plan of {len(self.plan)} steps has {len(self.plan) + 1} kernels, not {len(self.kernels)}"
            )

    def __getitem__(self, step: int) -> Kernel:
        return self.kernels[step]

    def __len__(self) -> int:
        return len(self.kernels)

    @property
    def tolerance(self) -> float:
        return self.task.tolerance
