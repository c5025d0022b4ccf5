"""The Status Interpreter of ActS (Fig. 9.5, §9.4.1): interpretative rules turn a status into internal events.

A rule ``condition -> event`` fires at time t when its condition holds on
status_t; every rule is tried at every tick, so the rules of a knowledge base
should say themselves when they exclude each other. Conditions are compiled
once into closures over the status' tuples (no names looked up per tick).
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from flexrr.acts.knowledge import (
    Abs,
    AllOf,
    AnyOf,
    Compare,
    Condition,
    Const,
    Derivative,
    EventTerm,
    Not,
    Quantity,
    Rule,
    Value,
)
from flexrr.acts.status import Status

_OPS: dict[str, Callable[[float, float], bool]] = {
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
    "==": operator.eq,
    "!=": operator.ne,
}


@dataclass(frozen=True, slots=True)
class TimedEvent:
    """An internal event and the time it was generated at."""

    event: EventTerm
    time: float

    def text(self) -> str:
        return f"{self.event.text()}@{self.time:g}"


def compile_quantity(q: Quantity) -> Callable[[Status], float]:
    if isinstance(q, Const):
        c = q.value
        return lambda s: c
    if isinstance(q, Value):
        i = q.index
        return lambda s: s.values[i]
    if isinstance(q, Derivative):
        j = q.index
        return lambda s: s.derivatives[j]
    inner = compile_quantity(q.arg)
    assert isinstance(q, Abs)
    return lambda s: abs(inner(s))


def compile_condition(c: Condition) -> Callable[[Status], bool]:
    """A closure evaluating ``c`` on a status (no eval: a tree walk done once)."""
    if isinstance(c, Compare):
        op, lhs, rhs = _OPS[c.op], compile_quantity(c.lhs), compile_quantity(c.rhs)
        return lambda s: op(lhs(s), rhs(s))
    if isinstance(c, AllOf):
        parts = tuple(compile_condition(p) for p in c.parts)
        return lambda s: all(p(s) for p in parts)
    if isinstance(c, AnyOf):
        alts = tuple(compile_condition(p) for p in c.parts)
        return lambda s: any(p(s) for p in alts)
    if isinstance(c, Not):
        part = compile_condition(c.part)
        return lambda s: not part(s)
    slot, accepted = c.slot, c.qualities
    return lambda s: s.qualities[slot] in accepted


class StatusInterpreter:
    """``status_interpreter(H, rules(a))`` of Alg. 11: the events the rules generate on the current status."""

    def __init__(self, rules: Sequence[Rule]) -> None:
        self.rules = tuple(rules)
        self._compiled = tuple((compile_condition(r.condition), r.event) for r in self.rules)

    def interpret(self, status: Status) -> tuple[TimedEvent, ...]:
        t = status.time
        return tuple(TimedEvent(event, t) for holds, event in self._compiled if holds(status))
