"""An event log (``supervise.log``) read back into what a run's report shows.

Everything here comes from the log alone, so a log written by a real robot
(the replay environment) or by an older flexrr gives the same kind of page:
fields an older log lacks (the goal's bounds, the predicted values, the
failing values, the reserve) are simply absent from the report.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flexrr.errors import InputError, UsageError
from flexrr.supervise import records
from flexrr.supervise.records import RepairAnswer, RepairKind

Values = Mapping[str, float | None]
Series = Mapping[str, Sequence[float | None]]


def _float(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, int | float):
        return None
    f = float(v)
    return f if math.isfinite(f) else None


@dataclass(frozen=True, slots=True)
class Condition:
    """A logged numeric condition ``const + Σ coef·fluent ⋈ 0`` (``terms`` empty when not linear)."""

    text: str
    op: str
    const: float | None = None
    terms: tuple[tuple[str, float], ...] = ()

    @property
    def linear(self) -> bool:
        return self.const is not None and bool(self.terms)

    def expr(self, values: Values) -> float | None:
        """lhs − rhs on ``values`` (``None`` when not linear or a fluent is undefined)."""
        if self.const is None or not self.terms:
            return None
        total = self.const
        for name, coef in self.terms:
            v = values.get(name)
            if v is None:
                return None
            total += coef * v
        return total

    @property
    def fluent(self) -> str | None:
        """The one fluent the condition bounds, when it reads exactly one."""
        return self.terms[0][0] if len(self.terms) == 1 and self.const is not None else None

    @property
    def bound(self) -> float | None:
        """For a one-fluent condition ``a·f + c ⋈ 0``: the bound ``−c / a`` on ``f``."""
        if self.fluent is None or self.const is None:
            return None
        return -self.const / self.terms[0][1]

    @property
    def fluent_op(self) -> str:
        """The comparison as it reads on the fluent (flipped when its coefficient is negative)."""
        if self.fluent is None or self.terms[0][1] > 0:
            return self.op
        return {">": "<", "<": ">", ">=": "<=", "<=": ">="}.get(self.op, self.op)

    def holds(self, value: float) -> bool:
        """Does the fluent's ``value`` meet the bound (exactly, no tolerance)?"""
        b = self.bound
        if b is None:
            return True
        op = self.fluent_op
        return {
            ">": value > b,
            ">=": value >= b,
            "<": value < b,
            "<=": value <= b,
        }.get(op, value == b)


def condition(doc: Mapping[str, Any]) -> Condition:
    terms = doc.get("terms")
    pairs: tuple[tuple[str, float], ...] = ()
    if isinstance(terms, dict):
        pairs = tuple((str(k), c) for k, v in terms.items() if (c := _float(v)) is not None)
    return Condition(str(doc.get("condition", "")), str(doc.get("op", "")), _float(doc.get("const")), pairs)


@dataclass(frozen=True, slots=True)
class Change:
    """One step of a reconfiguration: its action, the modality before and after."""

    step: int
    action: str
    before: str
    after: str


@dataclass(frozen=True, slots=True)
class Repair:
    """A repair attempt at step ``step`` (``plan``: the whole new plan when one was adopted)."""

    step: int
    kind: RepairKind
    answer: RepairAnswer
    proactive: bool
    plan: tuple[str, ...] | None
    changes: tuple[Change, ...]
    new_steps: tuple[int, ...]  # indices (in the new plan) of steps a replan put there
    predicted: Series
    cpu_s: float | None
    stability: float | None

    @property
    def adopted(self) -> bool:
        return self.plan is not None


@dataclass(frozen=True, slots=True)
class Failure:
    """Why a prediction failed: the condition, where, and (when logged) its value there."""

    step: int | None
    action: str | None
    kind: str
    condition: str
    at: Condition | None
    expr: float | None


@dataclass(frozen=True, slots=True)
class StepEvent:
    """One supervision step as logged: the observation before step ``index`` and what was decided."""

    index: int
    status: str
    observed: Values
    executed: str | None
    failure: Failure | None
    predicted: Series
    repairs: tuple[Repair, ...]
    preconditions: tuple[Condition, ...]
    reserve_room: tuple[float | None, ...]
    error: str | None


@dataclass(frozen=True, slots=True)
class ActsRecord:
    """A durative step under ActS: attitude samples, chronicles, modality switches (thesis Fig. 9.7)."""

    step: int
    action: str
    limit: Mapping[str, float]
    samples: tuple[Mapping[str, Any], ...]
    chronicles: tuple[Mapping[str, Any], ...]
    switches: tuple[Mapping[str, Any], ...]
    outcome: str
    progress: float | None
    violation: str | None = None


@dataclass(frozen=True, slots=True)
class RunLog:
    """A whole run read from its log."""

    domain: str | None
    problem: str | None
    config: Mapping[str, Any]
    plan: tuple[str, ...]
    goal: tuple[Condition, ...]
    steps: tuple[StepEvent, ...]
    summary: records.RunSummary | None
    acts: tuple[ActsRecord, ...] = ()
    plans: tuple[tuple[str, ...], ...] = field(default=())  # the plan after each adopted repair


class LogError(ValueError):
    """An event the report cannot read: ``index`` is its position in the log (0 = the start event)."""

    def __init__(self, index: int, message: str) -> None:
        super().__init__(message)
        self.index = index


def line_of(path: str | Path, index: int) -> int:
    """The line number of the ``index``-th event of a log (blank lines are not events)."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    events = [n for n, line in enumerate(lines, 1) if line.strip()]
    return events[index] if 0 <= index < len(events) else 1


def read_events(path: str | Path) -> list[dict[str, Any]]:
    """The events of a JSON-lines log; a bad line is an :class:`InputError` at its line."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"cannot read the event log {p}: {exc}") from None
    events = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InputError(str(p), n, exc.colno, f"not a JSON event: {exc.msg}") from None
        if not isinstance(event, dict):
            raise InputError(str(p), n, 1, "an event is a JSON object")
        events.append(event)
    if not events or _kind(events[0]) != "start":
        raise InputError(str(p), 1, 1, "an event log starts with a 'start' event")
    return events


def _kind(event: Mapping[str, Any]) -> str:
    kind = event.get("event") or event.get("kind")
    return str(kind) if kind is not None else ""


def _lines(text: Any) -> tuple[str, ...]:
    return tuple(line for line in str(text or "").splitlines() if line.strip())


def _split(step: str) -> tuple[str, str]:
    action, _, modality = step.partition(" @")
    return action.strip(), modality.strip() or "default"


def diff_plans(
    before: Sequence[str], after: Sequence[str], start: int
) -> tuple[tuple[Change, ...], tuple[int, ...]]:
    """The modality changes from ``start`` when the actions are the same, else the steps that are new.

    A step of ``after`` (from ``start``) is new when its action is not the
    one at the same index of ``before``.
    """
    rest_b = [_split(s) for s in before[start:]]
    rest_a = [_split(s) for s in after[start:]]
    if [a for a, _ in rest_b] == [a for a, _ in rest_a]:
        changes = tuple(
            Change(start + k, a, mb, ma)
            for k, ((a, mb), (_, ma)) in enumerate(zip(rest_b, rest_a, strict=True))
            if mb != ma
        )
        return changes, ()
    new = tuple(start + k for k, (a, _) in enumerate(rest_a) if k >= len(rest_b) or rest_b[k][0] != a)
    return (), new


def _series(doc: Any) -> dict[str, list[float | None]]:
    if not isinstance(doc, dict):
        return {}
    return {str(k): [_float(v) for v in vs] for k, vs in doc.items() if isinstance(vs, list)}


def _repair(doc: Mapping[str, Any], step: int, current: tuple[str, ...]) -> Repair:
    """The supervisor's repair record (read back by :meth:`records.Repair.from_json`), placed in the run."""
    record = records.Repair.from_json(doc)
    plan = None if record.plan is None else _lines(record.plan)
    changes: tuple[Change, ...] = ()
    new: tuple[int, ...] = ()
    if plan is not None:
        changes, new = diff_plans(current, plan, step)
    return Repair(
        step=step,
        kind=record.kind,
        answer=record.answer,
        proactive=record.proactive,
        plan=plan,
        changes=changes,
        new_steps=new,
        predicted=_series(record.predicted),
        cpu_s=_float(record.cpu_s),
        stability=_float(record.stability_previous),
    )


def _failure(doc: Any) -> Failure | None:
    if not isinstance(doc, dict):
        return None
    values = doc.get("values")
    at = condition(values) if isinstance(values, dict) else None
    step = doc.get("step")
    return Failure(
        step=step if isinstance(step, int) else None,
        action=doc.get("action"),
        kind=str(doc.get("kind", "")),
        condition=str(doc.get("condition", "")),
        at=at,
        expr=_float(values.get("expr")) if isinstance(values, dict) else None,
    )


def _observed(doc: Any) -> dict[str, float | None]:
    fluents = doc.get("fluents", {}) if isinstance(doc, dict) else {}
    return {str(k): _float(v) for k, v in fluents.items()} if isinstance(fluents, dict) else {}


def _step(doc: Mapping[str, Any], current: tuple[str, ...]) -> tuple[StepEvent, tuple[str, ...]]:
    """The step event and the plan after it (changed by an adopted repair)."""
    index = _index(doc.get("executed"), "executed")
    repairs = []
    docs = [r for r in doc.get("repairs", []) if isinstance(r, dict)]
    if isinstance(doc.get("reserve"), dict):
        docs.insert(0, doc["reserve"])
    for r in docs:
        repair = _repair(r, index, current)
        repairs.append(repair)
        if repair.plan is not None:
            current = repair.plan
    room = doc.get("reserve_room")
    event = StepEvent(
        index=index,
        status=str(doc.get("status", "")),
        observed=_observed(doc.get("observed")),
        executed=doc.get("execute"),
        failure=_failure(doc.get("failure")),
        predicted=_series(doc.get("predicted")),
        repairs=tuple(repairs),
        preconditions=tuple(condition(c) for c in doc.get("preconditions", []) if isinstance(c, dict)),
        reserve_room=tuple(_float(v) for v in room) if isinstance(room, list) else (),
        error=doc.get("error"),
    )
    return event, current


def _acts(doc: Mapping[str, Any]) -> ActsRecord:
    def dicts(key: str) -> tuple[Mapping[str, Any], ...]:
        value = doc.get(key)
        return tuple(v for v in value if isinstance(v, dict)) if isinstance(value, list) else ()

    limit = doc.get("limit")
    return ActsRecord(
        step=_index(doc.get("step"), "step"),
        action=str(doc.get("action", "")),
        limit={str(k): f for k, v in limit.items() if (f := _float(v)) is not None}
        if isinstance(limit, dict)
        else {},
        samples=dicts("samples"),
        chronicles=dicts("chronicles"),
        switches=dicts("switches"),
        outcome=str(doc.get("outcome", "")),
        progress=_float(doc.get("progress")),
        violation=str(doc["violation"]) if doc.get("violation") else None,
    )


def _index(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"'{what}' must be a whole number, not {json.dumps(value)}")
    return value


def parse(events: Sequence[Mapping[str, Any]]) -> RunLog:
    """The run an event log tells (its first event is ``start``); :class:`LogError` names a bad event."""
    for n, e in enumerate(events):
        try:
            if _kind(e) == "step":
                _index(e.get("executed"), "executed")
            elif _kind(e) == "acts":
                _index(e.get("step"), "step")
            if not isinstance(e.get("plan", ""), str) or not all(
                isinstance(r, dict) for r in e.get("repairs", [])
            ):
                raise ValueError("'plan' must be text and 'repairs' a list of objects")
        except (ValueError, TypeError, AttributeError) as exc:
            raise LogError(n, f"not an event the report can read: {exc}") from None
    try:
        return _parse(events)
    except (ValueError, TypeError, AttributeError, KeyError) as exc:
        raise LogError(0, f"not an event log the report can read: {exc!r}") from None


def _parse(events: Sequence[Mapping[str, Any]]) -> RunLog:
    start = events[0]
    current = _lines(start.get("plan"))
    plans = [current]
    steps, acts = [], []
    summary: records.RunSummary | None = None
    for e in events[1:]:
        kind = _kind(e)
        if kind == "step":
            event, after = _step(e, current)
            steps.append(event)
            if after is not current:
                plans.append(after)
                current = after
        elif kind == "acts":
            acts.append(_acts(e))
        elif kind == "summary":
            summary = records.RunSummary.from_json(e)
    goal = start.get("goal")
    config = start.get("config")
    return RunLog(
        domain=start.get("domain"),
        problem=start.get("problem"),
        config=config if isinstance(config, dict) else {},
        plan=_lines(start.get("plan")),
        goal=tuple(condition(c) for c in goal if isinstance(c, dict)) if isinstance(goal, list) else (),
        steps=tuple(steps),
        summary=summary,
        acts=tuple(acts),
        plans=tuple(plans),
    )
