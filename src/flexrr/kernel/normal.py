"""Simplification of a set of kernel comparisons (§8.2.1, §8.3.3 of the thesis).

Regression produces comparisons ``e op 0``; most are linear,
``c0 + Σ cᵢ·xᵢ op 0``. Simplifying them:

* a comparison without fluents is decided: a true one is dropped, a false
  one (or one whose value is undefined whatever the state) makes the kernel
  impossible — no state before the suffix lets it run;
* comparisons over the same linear expression, up to a positive or negative
  factor (``(power) ≥ 7`` and ``(power) − 12 > 0``, or ``2·x ≥ 4`` and
  ``−x + 5 ≥ 0``), are bounds on that expression: only the tightest lower and
  the tightest upper bound are kept (an ``=`` is both), and bounds that
  leave nothing between them make the kernel impossible;
* non-linear comparisons are kept as they are (duplicates dropped).

Kept comparisons are never rewritten: their expression is the one
regression produced, so the tolerance applies to the same value the
predictor tests. The bounds are compared *with* the tolerance (``x > 12``
means ``x − 12 > tol``), which is why simplification takes it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from flexrr.kernel.kernel import Comparison
from flexrr.task.expr import Linear

Bound = tuple[float, bool]  # (value, strict)


@dataclass(slots=True)
class _Bounds:
    """The tightest lower and upper bound seen on one linear expression, and the comparisons giving them."""

    lower: Bound | None = None
    lower_by: Comparison | None = None
    upper: Bound | None = None
    upper_by: Comparison | None = None


def _tighter_lower(new: Bound, old: Bound | None) -> bool:
    if old is None:
        return True
    return new[0] > old[0] or (new[0] == old[0] and new[1] and not old[1])


def _tighter_upper(new: Bound, old: Bound | None) -> bool:
    if old is None:
        return True
    return new[0] < old[0] or (new[0] == old[0] and new[1] and not old[1])


def bounds(c: Comparison, tol: float) -> tuple[tuple[tuple[int, float], ...], Bound | None, Bound | None]:
    """For a linear ``c`` with fluents: the expression scaled to a leading coefficient 1, and its bounds.

    ``λ·s + c0 op 0`` (λ the leading coefficient, ``s`` the scaled
    expression) holds, with tolerance ``tol``, exactly when ``s`` lies within
    the returned lower and upper bounds (``None``: unbounded).
    """
    expr = c.expr
    assert isinstance(expr, Linear) and expr.terms
    lam = expr.terms[0][1]
    key = tuple((f, k / lam) for f, k in expr.terms)
    const = expr.const
    # the comparison as bounds on g = λ·s + c0
    g_lower: Bound | None = None
    g_upper: Bound | None = None
    if c.op == ">=":
        g_lower = (-tol, False)
    elif c.op == ">":
        g_lower = (tol, True)
    elif c.op == "<=":
        g_upper = (tol, False)
    elif c.op == "<":
        g_upper = (-tol, True)
    else:
        g_lower, g_upper = (-tol, False), (tol, False)

    def on_s(b: Bound | None) -> Bound | None:
        return None if b is None else ((b[0] - const) / lam, b[1])

    if lam > 0:
        return key, on_s(g_lower), on_s(g_upper)
    return key, on_s(g_upper), on_s(g_lower)


def _empty(lower: Bound, upper: Bound) -> bool:
    return lower[0] > upper[0] or (lower[0] == upper[0] and (lower[1] or upper[1]))


def simplify(comparisons: Iterable[Comparison], tol: float) -> tuple[tuple[Comparison, ...], str | None]:
    """The simplified comparisons, and why they are unsatisfiable (``None`` if they may hold).

    Order is kept: each kept comparison appears where the first comparison
    over its expression appeared.
    """
    groups: dict[object, _Bounds | Comparison] = {}
    for c in comparisons:
        expr = c.expr
        if not isinstance(expr, Linear):
            groups.setdefault(("nonlinear", expr, c.op), c)
            continue
        if math.isnan(expr.const):
            return (), f"{_where(c)} {c.text} reads a value that is undefined whatever the state"
        if not expr.terms:
            if c.holds((), tol):
                continue
            return (), f"{_where(c)} {c.text} cannot hold from any state"
        key, lower, upper = bounds(c, tol)
        entry = groups.setdefault(key, _Bounds())
        assert isinstance(entry, _Bounds)
        if lower is not None and _tighter_lower(lower, entry.lower):
            entry.lower, entry.lower_by = lower, c
        if upper is not None and _tighter_upper(upper, entry.upper):
            entry.upper, entry.upper_by = upper, c
        if entry.lower is not None and entry.upper is not None and _empty(entry.lower, entry.upper):
            assert entry.lower_by is not None and entry.upper_by is not None
            return (), (
                f"{_where(entry.lower_by)} {entry.lower_by.text} and {_where(entry.upper_by)} "
                f"{entry.upper_by.text} cannot both hold"
            )
    out: list[Comparison] = []
    for entry in groups.values():
        if isinstance(entry, Comparison):
            out.append(entry)
            continue
        if entry.lower_by is not None:
            out.append(entry.lower_by)
        if entry.upper_by is not None and entry.upper_by is not entry.lower_by:
            out.append(entry.upper_by)
    return tuple(out), None


def _where(c: Comparison) -> str:
    return "the goal" if c.origin is None else f"step {c.origin}:"
