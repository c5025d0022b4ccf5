"""The ⊕ operator (Alg. 8 of the thesis): substitute a step's numeric effects into expressions.

A step's effects are first *composed* (:func:`compose`): each fluent it
changes gets its value after the step as an expression over the state before
it, with PDDL 2.1 semantics (every right-hand side reads the state before
the step; several effects on one fluent apply in order, as
:func:`flexrr.task.expr.apply_effects` does). ``increase``/``decrease`` add,
``assign`` replaces, ``scale-up`` multiplies and ``scale-down`` divides, so
the regression is exact for all five operators and for effects that read
other fluents. :func:`substitute` then replaces every fluent of an
expression by its composed value (line 3-4 of Alg. 8).

The arithmetic here keeps the linear normal form ``c0 + Σ cᵢ·xᵢ`` wherever
the result is linear, folds constants, and keeps a non-linear result (a
product of two changing fluents, a division by one) as a
:class:`~flexrr.task.expr.NonLinear` tree, which is evaluated as it is.
It differs from :mod:`flexrr.task.expr`'s helpers in one respect: an
undefined result stays undefined. A division by the constant 0 is the
constant ``nan`` (not an exception), ``nan`` times 0 stays ``nan``, and a
product by 0 of an expression that can divide by zero is not folded to 0,
because the predictor would read ``nan`` there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from flexrr.task.expr import NAN, EffectOp, Linear, NonLinear, NumEffect, NumExpr

UNDEFINED = Linear(NAN)


def variable(fluent: int) -> Linear:
    """The expression ``1·x`` for fluent id ``fluent``."""
    return Linear(0.0, ((fluent, 1.0),))


def is_undefined(e: NumExpr) -> bool:
    """True for the constant ``nan`` (a value undefined whatever the state)."""
    return isinstance(e, Linear) and math.isnan(e.const)


def has_division(e: NumExpr) -> bool:
    """True when evaluating ``e`` divides by a non-constant (so it may be ``nan`` on defined inputs)."""
    if isinstance(e, Linear):
        return False
    return e.op == "/" or any(has_division(a) for a in e.args)


def _linear(const: float, coefs: Mapping[int, float]) -> Linear:
    if math.isnan(const):
        return UNDEFINED
    return Linear(const, tuple(sorted((f, c) for f, c in coefs.items() if c != 0)))


def plus(a: NumExpr, b: NumExpr) -> NumExpr:
    """``a + b``."""
    if is_undefined(a) or is_undefined(b):
        return UNDEFINED
    if isinstance(a, Linear) and isinstance(b, Linear):
        return a.plus(b)
    if isinstance(a, Linear) and a.is_constant and a.const == 0:
        return b
    if isinstance(b, Linear) and b.is_constant and b.const == 0:
        return a
    return NonLinear("+", (a, b))


def times(a: NumExpr, k: float) -> NumExpr:
    """``k · a`` for a number ``k``."""
    if math.isnan(k) or is_undefined(a):
        return UNDEFINED
    if isinstance(a, Linear):
        if k == 0:
            return Linear(0.0)
        return a.scaled(k)
    if k == 1:
        return a
    if k == 0 and not has_division(a):
        return Linear(0.0)
    return NonLinear("*", (Linear(k), a))


def product(a: NumExpr, b: NumExpr) -> NumExpr:
    """``a · b``."""
    if isinstance(a, Linear) and a.is_constant:
        return times(b, a.const)
    if isinstance(b, Linear) and b.is_constant:
        return times(a, b.const)
    return NonLinear("*", (a, b))


def quotient(a: NumExpr, b: NumExpr) -> NumExpr:
    """``a / b``; the constant ``nan`` when ``b`` is the constant 0 (PDDL 2.1: undefined)."""
    if isinstance(b, Linear) and b.is_constant:
        if b.const == 0 or math.isnan(b.const):
            return UNDEFINED
        return times(a, 1.0 / b.const)
    if is_undefined(a):
        return UNDEFINED
    return NonLinear("/", (a, b))


def compose(effects: Sequence[NumEffect]) -> dict[int, NumExpr]:
    """Each fluent a step changes, mapped to its value after the step as an expression over the state before."""
    out: dict[int, NumExpr] = {}
    for e in effects:
        current = out.get(e.target, variable(e.target))
        rhs = e.expr
        if e.op == EffectOp.INCREASE:
            out[e.target] = plus(current, rhs)
        elif e.op == EffectOp.DECREASE:
            out[e.target] = plus(current, times(rhs, -1.0))
        elif e.op == EffectOp.ASSIGN:
            out[e.target] = rhs
        elif e.op == EffectOp.SCALE_UP:
            out[e.target] = product(current, rhs)
        elif e.op == EffectOp.SCALE_DOWN:
            out[e.target] = quotient(current, rhs)
        else:
            raise ValueError(f"unknown numeric effect {e.op!r} in {e.text}")
    return out


def assigned(effects: Sequence[NumEffect]) -> frozenset[int]:
    """Fluents whose value after the step does not depend on their value before (an ``assign`` among the effects)."""
    return frozenset(e.target for e in effects if e.op == EffectOp.ASSIGN)


def substitute(e: NumExpr, sigma: Mapping[int, NumExpr]) -> NumExpr:
    """``e`` with every fluent ``x`` replaced by ``sigma[x]`` (fluents not in ``sigma`` stay)."""
    if not sigma:
        return e
    if isinstance(e, Linear):
        if not any(f in sigma for f, _ in e.terms):
            return e
        const = e.const
        coefs: dict[int, float] = {}
        rest: list[NumExpr] = []
        for f, c in e.terms:
            s = sigma.get(f)
            if s is None:
                coefs[f] = coefs.get(f, 0.0) + c
            elif isinstance(s, Linear):
                const += c * s.const
                for g, d in s.terms:
                    coefs[g] = coefs.get(g, 0.0) + c * d
            else:
                rest.append(times(s, c))
        result: NumExpr = _linear(const, coefs)
        for r in rest:
            result = plus(result, r)
        return result
    args = tuple(substitute(a, sigma) for a in e.args)
    return rebuild(e.op, args)


def rebuild(op: str, args: Sequence[NumExpr]) -> NumExpr:
    """``op`` applied to ``args``, folded: constants evaluated, linear results in normal form."""
    if all(isinstance(a, Linear) and a.is_constant for a in args):
        value = NonLinear(op, tuple(args)).evaluate(())
        return UNDEFINED if math.isnan(value) else Linear(value)
    if op == "+":
        result = args[0]
        for a in args[1:]:
            result = plus(result, a)
        return result
    if op == "*":
        result = args[0]
        for a in args[1:]:
            result = product(result, a)
        return result
    num, den = args
    return quotient(num, den)
