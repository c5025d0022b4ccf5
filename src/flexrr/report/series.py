"""What each plot of a run's report draws, computed from the log: one :class:`FluentPlot` per bounded fluent.

A fluent is *bounded* when a numeric goal or the numeric precondition of an
executed step reads it alone (``(> (power r1) 300)``, ``(>= (memory r1) 2)``).
Its plot has the observed value before every step, the bound(s), the values
the plan predicted at the first step and before and after each repair, the
impasses, and the reserve band when the reserve was on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from flexrr.report.numbers import against, number
from flexrr.report.runlog import Condition, Repair, RunLog, StepEvent


@dataclass(frozen=True, slots=True)
class Prediction:
    """Predicted values of one fluent from step ``start`` on."""

    label: str
    kind: str  # plan | before | after
    start: int
    values: tuple[float | None, ...]


@dataclass(frozen=True, slots=True)
class Impasse:
    """A step where the plan was repaired (or a reserve was restored): its event and repairs."""

    step: int
    status: str
    event: StepEvent
    repairs: tuple[Repair, ...]

    @property
    def tag(self) -> str:
        adopted = [r for r in self.repairs if r.adopted]
        if not adopted:
            return "✗"
        kind = adopted[-1].kind
        if adopted[-1].proactive:
            return "r"
        return "R" if kind == "reconfigure" else "P"


@dataclass(frozen=True, slots=True)
class FluentPlot:
    fluent: str
    observed: tuple[tuple[int, float | None], ...]
    goals: tuple[Condition, ...]
    preconditions: tuple[tuple[int, Condition], ...]
    predictions: tuple[Prediction, ...]
    reserve: tuple[tuple[int, float, float], ...]


def observed(run: RunLog) -> dict[int, StepEvent]:
    """The first event at each step: the observation before that step."""
    out: dict[int, StepEvent] = {}
    for e in run.steps:
        out.setdefault(e.index, e)
    return out


def impasses(run: RunLog) -> tuple[Impasse, ...]:
    """Steps with an impasse (not valid) or an adopted proactive reconfiguration, in order."""
    out = []
    for e in run.steps:
        if e.status in ("partially-valid", "invalid") or any(r.adopted for r in e.repairs):
            out.append(Impasse(e.index, e.status, e, e.repairs))
    return tuple(out)


def bounded_fluents(run: RunLog) -> list[str]:
    """Fluents bounded by a goal (goal order first), then by an executed step's precondition."""
    names: list[str] = []
    for c in run.goal:
        if c.fluent is not None and c.fluent not in names:
            names.append(c.fluent)
    for e in run.steps:
        for c in e.preconditions:
            if c.fluent is not None and c.fluent not in names:
                names.append(c.fluent)
    return names


def _predictions(run: RunLog, fluent: str) -> list[Prediction]:
    out = []
    for e in run.steps:
        if fluent in e.predicted:
            kind = "plan" if e.status == "valid" else "before"
            label = (
                f"predicted at step {e.index}"
                if kind == "plan"
                else f"predicted before the repair at step {e.index}"
            )
            out.append(Prediction(label, kind, e.index, tuple(e.predicted[fluent])))
        for r in e.repairs:
            if r.adopted and fluent in r.predicted:
                what = (
                    "reserve reconfiguration"
                    if r.proactive
                    else r.kind.replace("reconfigure", "reconfiguration")
                )
                label = f"predicted after the {what} at step {e.index}"
                out.append(Prediction(label, "after", e.index, tuple(r.predicted[fluent])))
    return out


def _reserve(run: RunLog, fluent: str) -> list[tuple[int, float, float]]:
    out = []
    for k, cond in enumerate(run.goal):
        if cond.fluent != fluent or cond.bound is None:
            continue
        scale = abs(cond.terms[0][1])
        seen = set()
        for e in run.steps:
            if e.index in seen or k >= len(e.reserve_room):
                continue
            room = e.reserve_room[k]
            if room is None or room <= 0:
                continue
            seen.add(e.index)
            b, r = cond.bound, room / scale
            out.append((e.index, b, b + r) if cond.fluent_op in (">", ">=") else (e.index, b - r, b))
    return out


def fluent_plots(run: RunLog) -> list[FluentPlot]:
    obs = observed(run)
    steps = sorted(obs)
    plots = []
    for f in bounded_fluents(run):
        plots.append(
            FluentPlot(
                fluent=f,
                observed=tuple((i, obs[i].observed.get(f)) for i in steps),
                goals=tuple(c for c in run.goal if c.fluent == f),
                preconditions=tuple(
                    (e.index, c) for e in run.steps for c in e.preconditions if c.fluent == f
                ),
                predictions=tuple(_predictions(run, f)),
                reserve=tuple(_reserve(run, f)),
            )
        )
    return plots


def plot_json(plot: FluentPlot, marks: Sequence[Impasse]) -> dict[str, Any]:
    """What a plot draws, as the page embeds it for checks (``report-data``)."""
    return {
        "fluent": plot.fluent,
        "observed": [[i, v] for i, v in plot.observed],
        "bounds": [{"condition": c.text, "value": c.bound} for c in plot.goals],
        "preconditions": [[i, c.bound, c.text] for i, c in plot.preconditions],
        "predicted": [
            {"label": p.label, "start": p.start, "values": list(p.values)} for p in plot.predictions
        ],
        "impasses": [m.step for m in marks],
        "reserve": [list(r) for r in plot.reserve],
    }


# ------------------------------------------------------------------ words

#: How many changed or new steps a sentence lists (the plan's versions show them all).
SHOWN = 6


def fluent_value(cond: Condition, expr: float) -> float | None:
    """The fluent's value at which a one-fluent condition's lhs − rhs is ``expr``."""
    if cond.fluent is None or cond.const is None:
        return None
    return (expr - cond.const) / cond.terms[0][1]


def shortfall_words(cond: Condition, value: float) -> str:
    """``(power r1) = 294 against > 300: short by 6`` (or ``met, 2.5 to spare``), never hiding a shortfall."""
    bound = cond.bound
    if cond.fluent is None or bound is None:
        return f"lhs − rhs = {number(value)}"
    v, b = against(value, bound)
    gap = abs(value - bound)
    verdict = (
        f"met, {number(gap)} to spare"
        if cond.holds(value) and gap > 0
        else "met"
        if cond.holds(value)
        else f"short by {number(gap)}"
        if gap > 0
        else "short (at the bound)"
    )
    return f"{cond.fluent} = {v} against {cond.fluent_op} {b}: {verdict}"


def failure_words(e: StepEvent) -> str:
    """The failing condition of an impasse in words, with its predicted value when the log has it."""
    f = e.failure
    if f is None:
        return ""
    where = "the goal" if f.step is None else f"step {f.step} {f.action or ''}".rstrip()
    if f.kind == "propositional":
        return f"{where} needs {f.condition}, which the plan would not make true"
    if f.kind == "undefined":
        return f"{where}: {f.condition} reads an undefined value"
    text = f"{where} needs {f.condition}"
    if f.at is not None and f.expr is not None:
        value = fluent_value(f.at, f.expr)
        when = "at the end" if f.step is None else "before it"
        if value is not None:
            return f"{text}; predicted {when}: {shortfall_words(f.at, value)}"
        return f"{text}; predicted {when}: lhs − rhs = {number(f.expr)}"
    return text


def repair_words(r: Repair) -> str:
    """What a repair did: the modalities it changed, the steps a replan put in, or why it found nothing."""
    if not r.adopted:
        what = "ReCon" if r.kind == "reconfigure" else "the replanner"
        if r.proactive:
            return f"no reconfiguration keeps more of the reserve ({r.answer})"
        return f"{what}: {r.answer}"
    if r.changes:
        moves = "; ".join(f"step {c.step} {c.action}: {c.before} → {c.after}" for c in r.changes[:SHOWN])
        if len(r.changes) > SHOWN:
            moves += f"; and {len(r.changes) - SHOWN} more (see the plan's versions)"
        head = "reserve restored by reconfiguring" if r.proactive else "reconfigured"
        return f"{head} {len(r.changes)} step(s): {moves}"
    if r.kind == "reconfigure":
        return "back to the original modalities"
    assert r.plan is not None
    steps = ", ".join(r.plan[i] for i in r.new_steps[:SHOWN])
    if len(r.new_steps) > SHOWN:
        steps += f" and {len(r.new_steps) - SHOWN} more"
    return f"replanned ({r.kind}): {len(r.new_steps)} new step(s) from step {r.step}: {steps}"
