"""Closures for the search's hot paths: numeric expressions, preconditions and effects compiled once.

Search and the heuristic evaluate the same few expressions millions of
times; :meth:`flexrr.task.expr.Linear.evaluate` loops over its terms
through a method call each time. Here a linear form is turned once into a
closure specialised on its number of terms, which computes exactly what
``Linear.evaluate`` computes (the same operations in the same order, so
the same floats: a plan the search finds replays identically in the
predictor). Non-linear expressions keep their own ``evaluate``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from flexrr.task import expr as x
from flexrr.task.expr import EffectOp, NumCondition, NumEffect

Evaluator = Callable[[Sequence[float]], float]
Predicate = Callable[[Sequence[float]], bool]
Effects = Callable[[Sequence[float]], tuple[float, ...]]


def evaluator(expr: x.NumExpr) -> Evaluator:
    """``expr`` as a function of the values, for a linear form ``c0 + Σ cᵢ·xᵢ`` without a loop up to 3 terms."""
    if not isinstance(expr, x.Linear):
        return expr.evaluate
    c0 = expr.const
    terms = expr.terms
    if not terms:
        return lambda v: c0
    if len(terms) == 1:
        ((i, a),) = terms
        return lambda v: c0 + a * v[i]
    if len(terms) == 2:
        (i, a), (j, b) = terms
        return lambda v: c0 + a * v[i] + b * v[j]
    if len(terms) == 3:
        (i, a), (j, b), (k, c) = terms
        return lambda v: c0 + a * v[i] + b * v[j] + c * v[k]
    return expr.evaluate


def need(expr: x.NumExpr, strict: bool, tol: float) -> Evaluator:
    """How much ``expr`` must still rise for ``expr ≥ 0`` (``> 0`` when ``strict``) to hold with tolerance
    ``tol`` (≤ 0: it holds; ``inf`` when it is undefined), as :func:`flexrr.plan.heuristic.form_need`."""
    ev = evaluator(expr)
    inf = math.inf
    if strict:  # holds when value > tol

        def short_strict(v: Sequence[float]) -> float:
            n = tol - ev(v) + 1e-9
            return inf if n != n else n  # n != n: nan

        return short_strict

    def short(v: Sequence[float]) -> float:
        n = -tol - ev(v)
        return inf if n != n else n

    return short


def condition(cond: NumCondition, tol: float) -> Predicate:
    """``cond`` with tolerance ``tol`` (as :meth:`NumCondition.holds`): nan fails every comparison."""
    ev = evaluator(cond.expr)
    op = cond.op
    if op == ">=":
        return lambda v: ev(v) >= -tol
    if op == "<=":
        return lambda v: ev(v) <= tol
    if op == ">":
        return lambda v: ev(v) > tol
    if op == "<":
        return lambda v: ev(v) < -tol
    return lambda v: abs(ev(v)) <= tol


def conjunction(conds: Sequence[NumCondition], tol: float) -> Predicate:
    """Whether every condition of ``conds`` holds (the first failing one stops the test)."""
    tests = tuple(condition(c, tol) for c in conds)
    if not tests:
        return lambda v: True
    if len(tests) == 1:
        return tests[0]

    def holds(v: Sequence[float]) -> bool:
        for t in tests:  # noqa: SIM110 (a loop: no generator frame on the hottest path)
            if not t(v):
                return False
        return True

    return holds


def effects(effs: Sequence[NumEffect]) -> Effects:
    """The values after ``effs`` (PDDL 2.1: every right-hand side reads the values before), as
    :func:`flexrr.task.expr.apply_effects` computes them.

    Constant increments and decrements need no evaluation: each is one addition (``v - r`` and
    ``v + (-r)`` are the same float).
    """
    if all(
        e.op in (EffectOp.INCREASE, EffectOp.DECREASE) and isinstance(e.expr, x.Linear) and e.expr.is_constant
        for e in effs
    ):
        steps = tuple(
            (e.target, e.expr.const if e.op == EffectOp.INCREASE else -e.expr.const)
            for e in effs
            if isinstance(e.expr, x.Linear)
        )
        if len(steps) == 1:
            ((i, k),) = steps

            def one(v: Sequence[float]) -> tuple[float, ...]:
                new = list(v)
                new[i] += k
                return tuple(new)

            return one

        def shift(v: Sequence[float]) -> tuple[float, ...]:
            new = list(v)
            for i, k in steps:
                new[i] += k
            return tuple(new)

        return shift
    rhs = tuple(evaluator(e.expr) for e in effs)
    ops = tuple((e.op, e.target) for e in effs)

    def general(v: Sequence[float]) -> tuple[float, ...]:
        results = [f(v) for f in rhs]
        new = list(v)
        for (op, target), r in zip(ops, results, strict=True):
            x.apply_effect(new, op, target, r)
        return tuple(new)

    return general
