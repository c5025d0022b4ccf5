"""Compiled numeric expressions, conditions and effects over fluent ids.

Grounding compiles every expression once. Static fluents are already numbers,
so most expressions become a :class:`Linear` form ``c0 + Σ cᵢ·xᵢ`` over the
dynamic fluents (thesis §5.4: invariant analysis turns ``distance * burn``
into a constant). What stays non-linear (a product of two changing fluents, a
division by one) is a small :class:`NonLinear` tree. An undefined value is
``nan``; it propagates, and every comparison with it is false, which is how
an undefined read makes an action inapplicable (PDDL 2.1). Division by zero
gives ``nan`` as well.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Union

NAN = math.nan


@dataclass(frozen=True, slots=True)
class Linear:
    """``const + Σ coef·values[id]`` with terms sorted by fluent id, no zero coefficients."""

    const: float
    terms: tuple[tuple[int, float], ...] = ()

    def evaluate(self, values: Sequence[float]) -> float:
        total = self.const
        for fid, coef in self.terms:
            total += coef * values[fid]
        return total

    @property
    def is_constant(self) -> bool:
        return not self.terms

    def fluents(self) -> frozenset[int]:
        return frozenset(fid for fid, _ in self.terms)

    def scaled(self, k: float) -> Linear:
        if k == 0:
            return Linear(0.0)
        return Linear(self.const * k, tuple((f, c * k) for f, c in self.terms))

    def plus(self, other: Linear) -> Linear:
        coefs = dict(self.terms)
        for f, c in other.terms:
            coefs[f] = coefs.get(f, 0.0) + c
        return Linear(self.const + other.const, tuple(sorted((f, c) for f, c in coefs.items() if c != 0)))


@dataclass(frozen=True, slots=True)
class NonLinear:
    """A product, quotient or sum that is not linear in the dynamic fluents."""

    op: str  # "+", "*", "/"
    args: tuple[NumExpr, ...]

    def evaluate(self, values: Sequence[float]) -> float:
        if self.op == "+":
            return sum(a.evaluate(values) for a in self.args)
        if self.op == "*":
            result = 1.0
            for a in self.args:
                result *= a.evaluate(values)
            return result
        num, den = (a.evaluate(values) for a in self.args)
        if den == 0 or math.isnan(den):
            return NAN
        return num / den

    def fluents(self) -> frozenset[int]:
        out: frozenset[int] = frozenset()
        for a in self.args:
            out |= a.fluents()
        return out


NumExpr = Union[Linear, NonLinear]


def add(a: NumExpr, b: NumExpr) -> NumExpr:
    if isinstance(a, Linear) and isinstance(b, Linear):
        return a.plus(b)
    return NonLinear("+", (a, b))


def scale(a: NumExpr, k: float) -> NumExpr:
    if isinstance(a, Linear):
        return a.scaled(k)
    return NonLinear("*", (Linear(k), a))


def multiply(a: NumExpr, b: NumExpr) -> NumExpr:
    if isinstance(a, Linear) and a.is_constant:
        return scale(b, a.const)
    if isinstance(b, Linear) and b.is_constant:
        return scale(a, b.const)
    return NonLinear("*", (a, b))


def divide(a: NumExpr, b: NumExpr) -> NumExpr:
    """``a / b``; raises ZeroDivisionError when ``b`` is the constant 0."""
    if isinstance(b, Linear) and b.is_constant:
        if b.const == 0:
            raise ZeroDivisionError
        return scale(a, 1.0 / b.const)
    return NonLinear("/", (a, b))


def project(e: NumExpr, index: Mapping[int, int], values: Sequence[float]) -> NumExpr:
    """``e`` over new variables: each fluent ``f`` in ``index`` becomes variable ``index[f]``, every other
    fluent its value ``values[f]``; constant parts are folded (a division by a non-zero constant becomes a
    scaling, a sub-expression over constants its value)."""
    if isinstance(e, Linear):
        const = e.const
        terms: list[tuple[int, float]] = []
        for f, c in e.terms:
            k = index.get(f)
            if k is None:
                const += c * values[f]
            else:
                terms.append((k, c))
        return Linear(const, tuple(sorted(terms)))
    args = tuple(project(a, index, values) for a in e.args)
    if all(isinstance(a, Linear) and a.is_constant for a in args):
        return Linear(NonLinear(e.op, args).evaluate(()))
    if e.op == "+":
        out: NumExpr = args[0]
        for a in args[1:]:
            out = add(out, a)
        return out
    if e.op == "*":
        out = args[0]
        for a in args[1:]:
            out = multiply(out, a)
        return out
    den = args[1]
    if isinstance(den, Linear) and den.is_constant and den.const != 0:
        return scale(args[0], 1.0 / den.const)
    return NonLinear("/", args)


def compare(e: float, op: str, tol: float) -> bool:
    """``e op 0`` with tolerance: values closer than ``tol`` are equal (see :class:`NumCondition`)."""
    if op == ">=":
        return e >= -tol
    if op == "<=":
        return e <= tol
    if op == ">":
        return e > tol
    if op == "<":
        return e < -tol
    return abs(e) <= tol


@dataclass(frozen=True, slots=True)
class NumCondition:
    """``expr op 0`` where ``expr`` is lhs − rhs; ``text`` is the ground PDDL condition.

    With tolerance ``tol`` two values closer than ``tol`` count as equal, so
    ``>=`` holds for ``e ≥ −tol``, ``>`` only for ``e > tol`` (the negation of
    ``<=``), and ``=`` for ``|e| ≤ tol``.
    """

    expr: NumExpr
    op: str
    text: str

    def holds(self, values: Sequence[float], tol: float) -> bool:
        return compare(self.expr.evaluate(values), self.op, tol)


class EffectOp(StrEnum):
    """The PDDL 2.1 assignment operators of a numeric effect (equal to their PDDL names)."""

    ASSIGN = "assign"
    INCREASE = "increase"
    DECREASE = "decrease"
    SCALE_UP = "scale-up"
    SCALE_DOWN = "scale-down"


@dataclass(frozen=True, slots=True)
class NumEffect:
    """``(op target expr)`` on a dynamic fluent id."""

    op: EffectOp
    target: int
    expr: NumExpr
    text: str


def effect_undefined(effect: NumEffect, values: Sequence[float]) -> bool:
    """True when ``effect`` cannot be applied in ``values``: its right-hand side is undefined (``nan``: an
    undefined fluent read, a division by zero), it changes an undefined fluent other than by ``assign``,
    or it scales down by zero (PDDL 2.1: the action is then inapplicable)."""
    if effect.op != EffectOp.ASSIGN and math.isnan(values[effect.target]):
        return True
    value = effect.expr.evaluate(values)
    return math.isnan(value) or (effect.op == EffectOp.SCALE_DOWN and value == 0.0)


def apply_effect(values: list[float], op: EffectOp, target: int, r: float) -> None:
    """``values[target] op= r`` in place (PDDL 2.1; scaling down by 0 leaves the fluent undefined)."""
    if op == EffectOp.INCREASE:
        values[target] += r
    elif op == EffectOp.DECREASE:
        values[target] -= r
    elif op == EffectOp.ASSIGN:
        values[target] = r
    elif op == EffectOp.SCALE_UP:
        values[target] *= r
    else:
        values[target] /= r if r != 0 else NAN


def apply_effects(values: Sequence[float], effects: Sequence[NumEffect]) -> list[float]:
    """Apply numeric effects with PDDL 2.1 semantics: every right-hand side reads ``values``."""
    rhs = [e.expr.evaluate(values) for e in effects]
    new = list(values)
    for e, r in zip(effects, rhs, strict=True):
        apply_effect(new, e.op, e.target, r)
    return new
