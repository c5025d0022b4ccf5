"""Kernels written as the thesis writes them: ``(power r1) > 12``, ``(f2) < -4``.

A linear comparison ``c0 + Σ cᵢ·xᵢ op 0`` is written ``Σ cᵢ·xᵢ op −c0``
with a positive leading coefficient (the operator flipped when the
expression is negated); a non-linear one as an infix expression compared
with its constant part.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from flexrr.kernel.kernel import Comparison, Kernel
from flexrr.task.expr import Linear, NonLinear, NumExpr
from flexrr.task.task import Task

_FLIP = {">=": "<=", ">": "<", "<=": ">=", "<": ">", "=": "="}


def number(v: float) -> str:
    """A number as short as exact enough: ``12``, ``-4``, ``0.5``, ``1234567``; ``inf`` past the floats."""
    if not math.isfinite(v):
        return str(v)  # 'inf', '-inf', 'nan': a value that overflowed the floats
    if abs(v) < 1e15 and v == int(v):
        return str(int(v))
    return f"{v:.12g}"


def _terms(task: Task, terms: tuple[tuple[int, float], ...]) -> str:
    out = ""
    for k, (f, c) in enumerate(terms):
        name = task.fluents[f]
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        term = name if mag == 1 else f"{number(mag)}*{name}"
        if k == 0:
            out = term if sign == "+" else f"-{term}"
        else:
            out += f" {sign} {term}"
    return out


def expression(task: Task, e: NumExpr) -> str:
    """``e`` in infix notation with fluent names."""
    if isinstance(e, Linear):
        if not e.terms:
            return number(e.const)
        text = _terms(task, e.terms)
        if e.const:
            text += f" {'-' if e.const < 0 else '+'} {number(abs(e.const))}"
        return text
    return _nonlinear(task, e)


def _nonlinear(task: Task, e: NonLinear) -> str:
    parts = []
    for a in e.args:
        text = expression(task, a)
        if isinstance(a, NonLinear) or (
            isinstance(a, Linear) and (len(a.terms) > 1 or (a.terms and a.const))
        ):
            text = f"({text})" if e.op != "+" else text
        parts.append(text)
    return f" {e.op} ".join(parts)


def comparison(task: Task, c: Comparison) -> str:
    """One kernel comparison, e.g. ``(power r1) > 12``."""
    e = c.expr
    if isinstance(e, Linear):
        if not e.terms:
            return f"{number(e.const)} {c.op} 0"
        terms, const, op = e.terms, e.const, c.op
        if terms[0][1] < 0:
            terms = tuple((f, -k) for f, k in terms)
            const, op = -const, _FLIP[op]
        return f"{_terms(task, terms)} {op} {number(-const + 0.0)}"
    # a non-linear sum with a constant: move the constant to the right-hand side
    if e.op == "+":
        const = sum(a.const for a in e.args if isinstance(a, Linear) and not a.terms)
        rest = [a for a in e.args if not (isinstance(a, Linear) and not a.terms)]
        lhs = " + ".join(expression(task, a) for a in rest)
        return f"{lhs} {c.op} {number(-const + 0.0)}"
    return f"{expression(task, e)} {c.op} 0"


def kernel_lines(task: Task, kernel: Kernel) -> list[str]:
    """Kⁱ line by line: atoms, atoms that must be false, comparisons, definedness requirements."""
    if kernel.impossible is not None:
        return [f"impossible: {kernel.impossible}"]
    lines = [task.atoms[a] for a in sorted(kernel.prop.pos)]
    lines += [f"(not {task.atoms[a]})" for a in sorted(kernel.prop.neg)]
    lines += [comparison(task, c) for c in kernel.num.comparisons]
    lines += [f"{expression(task, e)} is defined" for e in kernel.num.defined_exprs]
    return lines


def lhs_value(c: Comparison, values: Sequence[float]) -> float:
    """The value of the left-hand side of :func:`comparison`'s text in ``values`` (what an operator compares)."""
    e = c.expr
    if isinstance(e, Linear):
        value = e.evaluate(values) - e.const
        return -value if e.terms and e.terms[0][1] < 0 else value
    const = 0.0
    if e.op == "+":
        const = sum(a.const for a in e.args if isinstance(a, Linear) and not a.terms)
    return e.evaluate(values) - const
