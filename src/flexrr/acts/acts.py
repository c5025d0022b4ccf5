"""ActS, the action supervisor (thesis Ch. 9): one tick of Monitoring (Alg. 11) and Active-Controller (Alg. 12).

:class:`ActS` supervises one running durative action. Each call of
:meth:`ActS.tick` takes the raw sample of that control period and runs the
modules of Fig. 9.5 in order: the Status Estimator, the invariant check (an
invariant that fails aborts in *this* tick: :attr:`Tick.violation` says which
condition and nothing else runs), the Status Interpreter, the Temporal
Reasoner and the Active Controller, which may ask for one modality change.
The caller (the environment driving the action) applies the switch or the
abort; :class:`ActS` only decides.

Invariants come from the domain: :func:`invariant_from_action` reads the
action's ``:condition (over all ...)`` comparisons and evaluates them on the
status with this mapping of fluent names (arguments, such as the rover, are
ignored: ActS supervises one platform):

* ``(X ?r)``            → the value of status variable X (``pitch``, ``roll``, degrees);
* ``(X-derivative ?r)`` → its derivative (degrees per second).

Propositional over-all conditions are left to FLEX-RR (they concern the
plan's state, not the sampled status).
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from flexrr.acts.chronicle import Recognition, TemporalReasoner
from flexrr.acts.control import ActiveController, Heuristic
from flexrr.acts.interpret import StatusInterpreter, TimedEvent
from flexrr.acts.knowledge import Direction, KnowledgeBase
from flexrr.acts.status import DERIVATIVE_SUFFIX, Status, StatusEstimator
from flexrr.lang import model as m
from flexrr.supervise.environment import Sample
from flexrr.task.task import GroundAction, Task

__all__ = [
    "ActS",
    "Direction",
    "Heuristic",
    "Recognition",
    "Status",
    "Tick",
    "TimedEvent",
    "invariant_from_action",
    "speed_of",
]

Invariant = Callable[[Status], str | None]


@dataclass(frozen=True)
class Tick:
    """What one control period saw and decided.

    ``switch_to`` is the modality to submit now (None: keep the current one);
    ``violation`` the text of the over-all condition that fails (None: fine),
    in which case the action must be aborted in this tick.
    """

    time: float
    status: Status
    events: tuple[TimedEvent, ...]
    recognised: tuple[Recognition, ...]
    switch_to: str | None
    violation: str | None


def speed_of(kb: KnowledgeBase, action: str, modality: str) -> float:
    """The speed (m/s) the knowledge base sets for ``modality`` of ``action``."""
    setting = kb.action(action).modality(modality)
    if setting is None:
        raise KeyError(f"{kb.path}: {action} has no modality {modality}")
    return setting.speed


class ActS:
    """The supervisor of one durative action type (``drive``) over successive runs of it."""

    def __init__(
        self,
        kb: KnowledgeBase,
        action: str,
        modalities: Sequence[str],
        invariant: Invariant,
        *,
        safe: Callable[[], Sequence[str]] | None = None,
        room: Callable[[str], float] | None = None,
        heuristic: Heuristic = Heuristic.THESIS,
    ) -> None:
        """``modalities`` in MMA order; ``safe`` gives the safe execution modalities of the current step (Def. 18).

        ``safe`` and ``room`` are called only in ticks where a chronicle is
        recognised, so they may be as costly as a kernel check.
        """
        knowledge = kb.action(action)
        self.kb = kb
        self.action = action
        self.invariant = invariant
        self.safe = safe
        self.estimator = StatusEstimator(kb)
        self.interpreter = StatusInterpreter(knowledge.rules)
        self.reasoner = TemporalReasoner(knowledge.chronicles)
        self.controller = ActiveController(knowledge, modalities, heuristic, room)
        self._modality: str | None = None
        self.nominal: str | None = None
        self.started = 0.0

    def start(self, modality: str, time: float) -> None:
        """A new run of the action starts in ``modality`` (the plan's: the nominal one) at ``time``."""
        if modality not in self.controller.speeds:
            raise ValueError(f"{self.action} has no modality {modality}")
        self._modality = modality
        self.nominal = modality
        self.estimator.reset()
        self.reasoner.reset()
        self.started = time

    @property
    def modality(self) -> str:
        """The modality the action runs in now."""
        if self._modality is None:
            raise RuntimeError("ActS.start() has not been called")
        return self._modality

    def tick(self, sample: Sample) -> Tick:
        """One control period: estimate, check the invariant, interpret, recognise, control."""
        current = self.modality
        status = self.estimator.observe(sample)
        violation = self.invariant(status)
        if violation is not None:
            return Tick(status.time, status, (), (), None, violation)
        events = self.interpreter.interpret(status)
        recognised = self.reasoner.advance(status.time, events)
        switch = None
        if recognised:
            assert self.nominal is not None
            switch = self.controller.choose(
                current, self.nominal, (r.direction for r in recognised), self.safe
            )
            if switch is not None:
                self._modality = switch
        return Tick(status.time, status, events, recognised, switch, violation)


_OPS: dict[str, Callable[[float, float], bool]] = {
    "<": operator.lt,
    "<=": operator.le,
    "=": operator.eq,
    ">=": operator.ge,
    ">": operator.gt,
}


def _expression(e: m.Expr, variables: Sequence[str] | None) -> Callable[[Status], float]:
    if isinstance(e, m.Number):
        c = e.value
        return lambda s: c
    if isinstance(e, m.FluentTerm):
        name = e.function
        if variables is None:
            return lambda s: s.fluent(name)
        if name in variables:
            i = variables.index(name)
            return lambda s: s.values[i]
        base = name[: -len(DERIVATIVE_SUFFIX)]
        if name.endswith(DERIVATIVE_SUFFIX) and base in variables:
            j = variables.index(base)
            return lambda s: s.derivatives[j]
        raise ValueError(
            f"over all: {name} is no status variable (known: {', '.join(variables)} and -derivative)"
        )
    args = tuple(_expression(a, variables) for a in e.args)
    return _arithmetic(e.op, args)


def _arithmetic(op: str, args: tuple[Callable[[Status], float], ...]) -> Callable[[Status], float]:
    if op == "-" and len(args) == 1:
        (a,) = args
        return lambda s: -a(s)
    if op == "-":
        a, b = args
        return lambda s: a(s) - b(s)
    if op == "/":
        a, b = args
        return lambda s: a(s) / b(s)
    if op == "+":
        return lambda s: sum(f(s) for f in args)
    product = args

    def times(s: Status) -> float:
        out = 1.0
        for f in product:
            out *= f(s)
        return out

    return times


def _text(e: m.Expr) -> str:
    if isinstance(e, m.Number):
        return f"{e.value:g}"
    if isinstance(e, m.FluentTerm):
        return "(" + " ".join([e.function, *(t.name for t in e.args)]) + ")"
    return "(" + " ".join([e.op, *(_text(a) for a in e.args)]) + ")"


def invariant_from_action(
    action: m.Action | GroundAction, *, kb: KnowledgeBase | None = None, task: Task | None = None
) -> Invariant:
    """The over-all invariant of ``action`` as a check on a status: the first failing condition's text, or None.

    A ground action is read through its schema in ``task.domain`` (grounding
    folds status fluents, which no action changes, into constants, so the
    lifted conditions are the ones to evaluate). With ``kb`` the fluent names
    are resolved once, and a name that is no status variable of ``kb`` raises
    ValueError here; without it they are looked up on each status.
    """
    if isinstance(action, GroundAction):
        if task is None:
            raise ValueError("a ground action's invariant needs its task")
        schema = task.domain.action(action.schema)
        assert schema is not None
        action = schema
    variables = None if kb is None else tuple(v.name for v in kb.variables)
    checks: list[
        tuple[Callable[[float, float], bool], Callable[[Status], float], Callable[[Status], float], str]
    ] = []
    for c in action.over_all:
        if isinstance(c, m.Comparison):
            text = f"({c.op} {_text(c.lhs)} {_text(c.rhs)})"
            checks.append((_OPS[c.op], _expression(c.lhs, variables), _expression(c.rhs, variables), text))
    frozen = tuple(checks)

    def violation(status: Status) -> str | None:
        for op, lhs, rhs, text in frozen:
            if not op(lhs(status), rhs(status)):
                return text
        return None

    return violation
