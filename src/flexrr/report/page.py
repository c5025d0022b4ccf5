"""The run report: one self-contained HTML page (inline SVG, no scripts to run, nothing to fetch).

Sections: the run in plain words (outcome and why, repairs, stability,
repair CPU, how each goal ended), one plot per bounded fluent, the plan as
a timeline of its versions, the step table with the failing condition of
each impasse, and, when the log has ActS records, each drive's attitude
against the invariant limit (thesis Fig. 9.7). The plotted values are also
embedded as JSON (``<script type="application/json" id="report-data">``).
"""

from __future__ import annotations

import html
import json
import zlib
from collections.abc import Mapping, Sequence
from typing import Any

from flexrr.report import svg
from flexrr.report.numbers import number
from flexrr.report.runlog import ActsRecord, RunLog, parse
from flexrr.report.series import (
    FluentPlot,
    Impasse,
    failure_words,
    fluent_plots,
    impasses,
    observed,
    plot_json,
    repair_words,
    shortfall_words,
)
from flexrr.supervise.records import Outcome

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1000px; margin: 1.5em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.88em; }
td, th { border: 1px solid #bbb; padding: 0.2em 0.5em; vertical-align: top; text-align: left; }
th { background: #f0f0f0; }
.ok { color: #1b6e1b; font-weight: bold; } .bad { color: #b00020; font-weight: bold; }
.figure { margin: 1em 0 1.6em; break-inside: avoid; }
svg.plot { max-width: 100%; height: auto; font-size: 11px; }
svg .tick { fill: #555; font-size: 10px; } svg .axis { fill: #222; font-size: 11px; }
svg .tag { font-size: 11px; font-weight: bold; }
.legend { font-size: 0.85em; } .key { margin-right: 1.2em; white-space: nowrap; }
.key i { display: inline-block; width: 2em; margin-right: 0.3em; vertical-align: middle; }
.key i.band { height: 0.8em; opacity: 0.3; }
.chip { display: inline-block; padding: 0 0.4em; border-radius: 3px; color: #fff; font-size: 0.9em; }
td.changed { outline: 2px solid #b00020; } td.new { outline: 2px dashed #0072B2; }
td.done { opacity: 0.75; }
ul.marks { font-size: 0.9em; margin-top: 0.2em; }
code { background: #f4f4f4; padding: 0 0.2em; }
@media print { body { max-width: none; } h2 { break-after: avoid; } }
"""


def _e(text: object) -> str:
    return html.escape(str(text), quote=False)


def _a(text: object) -> str:
    return html.escape(str(text), quote=True)


def modality_colour(name: str) -> str:
    """A stable colour per modality name."""
    return svg.PALETTE[zlib.crc32(name.encode()) % (len(svg.PALETTE) - 2)]


# ------------------------------------------------------------------ header


def _counts(marks: Sequence[Impasse]) -> str:
    reactive = [r for m in marks for r in m.repairs if r.adopted and not r.proactive]
    kinds = {"reconfigure": 0, "replan": 0, "kernel-replan": 0}
    for r in reactive:
        kinds[r.kind] = kinds.get(r.kind, 0) + 1
    proactive = sum(r.adopted and r.proactive for m in marks for r in m.repairs)
    failed = sum(not r.adopted and not r.proactive for m in marks for r in m.repairs)
    parts = [
        f"{kinds['reconfigure']} reconfiguration(s)",
        f"{kinds['replan']} replan(s)",
    ]
    if kinds["kernel-replan"]:
        parts.append(f"{kinds['kernel-replan']} kernel replan(s)")
    if proactive:
        parts.append(f"{proactive} reconfiguration(s) to keep the reserve")
    if failed:
        parts.append(f"{failed} attempt(s) that found nothing")
    return ", ".join(parts)


def _config(config: Mapping[str, Any]) -> str:
    mode = str(config.get("mode", "?")).upper()
    reserve = config.get("reserve")
    parts = [mode]
    if isinstance(reserve, int | float):
        parts.append(f"reserve {number(reserve)} σ" if reserve > 0 else "no reserve (reactive)")
    if config.get("backend"):
        parts.append(f"ReCon backend {config['backend']}")
    if config.get("planner"):
        parts.append(f"planner {config['planner']}")
    return ", ".join(parts)


def _final_values(run: RunLog) -> Mapping[str, float | None]:
    if run.summary is not None and run.summary.final_state:
        fluents = run.summary.final_state.get("fluents", {})
        if isinstance(fluents, dict):
            return {k: v if isinstance(v, int | float) else None for k, v in fluents.items()}
    obs = observed(run)
    return obs[max(obs)].observed if obs else {}


def header_html(run: RunLog, marks: Sequence[Impasse]) -> str:
    s = run.summary
    outcome = "unknown (the log has no summary)" if s is None else s.outcome.value
    css = "ok" if outcome == Outcome.SUCCESS.value else "bad"
    title = f"{run.domain or 'unknown domain'} · {run.problem or 'unknown problem'}"
    rows = [
        ("domain / problem", _e(title)),
        ("configuration", _e(_config(run.config))),
        ("outcome", f"<span class='{css}'>{_e(outcome)}</span>: {_e('' if s is None else s.reason)}"),
        (
            "steps executed",
            f"{_e(max(0, len(observed(run)) - 1) if s is None else s.steps)} (the original plan had {len(run.plan)})",
        ),
        ("repairs", _e(_counts(marks))),
    ]
    if s is not None:
        rows.append(("stability against the original plan", number(s.stability, 3)))
        rows.append(("repair CPU", f"{number(s.repair_cpu_s, 2)} s"))
    final = _final_values(run)
    for cond in run.goal:
        value = cond.expr(final) if cond.fluent is None else final.get(cond.fluent)
        if value is not None:
            rows.append((f"goal {_e(cond.text)}", _e(shortfall_words(cond, value))))
    body = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows)
    return f"<h1>flexrr run: {_e(title)}</h1><table class='header'>{body}</table>"


def glance_html(run: RunLog, marks: Sequence[Impasse]) -> str:
    """One line per impasse: what ran short, when, what flexrr changed."""
    if not marks:
        return "<p>The plan ran as it was: no impasse, no repair.</p>"
    items = []
    for m in marks:
        why = failure_words(m.event) or "the reserve on a goal ran short"
        did = "; ".join(repair_words(r) for r in m.repairs) or "no repair attempted"
        items.append(f"<li><b>Before step {m.step}</b>: {_e(why)}. <i>{_e(did)}</i>.</li>")
    return "<h2>What happened</h2><ul>" + "".join(items) + "</ul>"


# ------------------------------------------------------------------ plots


_LINES = {"plan": ("#777777", "2 3"), "before": ("#D55E00", "6 3"), "after": ("#009E73", "6 3")}


def _chart(plot: FluentPlot, marks: Sequence[Impasse], last: int) -> svg.Chart:
    lines = [
        svg.Line(
            f"observed {plot.fluent}", tuple((float(i), v) for i, v in plot.observed), "#0072B2", markers=True
        )
    ]
    for p in plot.predictions:
        colour, dash = _LINES[p.kind]
        points = tuple((float(p.start + k), v) for k, v in enumerate(p.values))
        lines.append(svg.Line(p.label, points, colour, dash, css=f"predicted {p.kind}"))
    rules = [svg.Rule(f"goal {c.text}", c.bound) for c in plot.goals if c.bound is not None]
    for i, c in plot.preconditions:
        if c.bound is not None:
            rules.append(
                svg.Rule(f"step {i} needs {c.text}", c.bound, "#8a4b00", i - 0.3, i + 0.3, css="precondition")
            )
    markers = [
        svg.Marker(float(m.step), m.tag, f"step {m.step}: " + "; ".join(repair_words(r) for r in m.repairs))
        for m in marks
    ]
    bands = []
    if plot.reserve:
        band = tuple((float(i), lo, hi) for i, lo, hi in plot.reserve)
        bands.append(svg.Band("reserve kept against the model's error", band))
    bound_names = ", ".join(c.text for c in plot.goals) or "preconditions of the executed steps"
    return svg.Chart(
        title=f"{plot.fluent} against {bound_names}",
        x_label="step (state before it; the last is the final state)",
        y_label=plot.fluent,
        lines=tuple(lines),
        rules=tuple(rules),
        markers=tuple(markers),
        bands=tuple(bands),
        x_range=(0.0, float(max(last, 1))),
        integer_x=True,
        attributes={
            "fluent": plot.fluent,
            "bounds": json.dumps([c.text for c in plot.goals]),
            "impasses": " ".join(str(m.step) for m in marks),
        },
    )


def plots_html(plots: Sequence[FluentPlot], marks: Sequence[Impasse], last: int) -> str:
    if not plots:
        return (
            "<h2>Resources</h2><p>This log records no numeric bounds (it was written by a flexrr older than "
            "the report, or the task has no numeric goal or precondition).</p>"
        )
    out = [
        "<h2>Resources against their bounds</h2><p>Observed value before each step (blue), the bound "
        "(red dashed; brown ticks: a step's precondition), what the plan predicted (dashed, from the step "
        "of the prediction on) and the impasses (R reconfigured, P replanned, r reconfigured to keep the "
        "reserve, ✗ no repair).</p>"
    ]
    labels = "".join(
        f"<li><b>{_e(m.tag)}</b> step {m.step}: {_e('; '.join(repair_words(r) for r in m.repairs))}</li>"
        for m in marks
    )
    for plot in plots:
        chart = _chart(plot, marks, last)
        out.append(
            f"<div class='figure'><h3>{_e(chart.title)}</h3>{svg.render(chart)}{svg.legend(chart)}"
            f"<ul class='marks'>{labels}</ul></div>"
        )
    return "".join(out)


# ------------------------------------------------------------------ plan and steps


def _cell(step: str | None, previous: str | None, new: bool, done: bool) -> str:
    if step is None:
        return "<td></td>"
    action, _, modality = step.partition(" @")
    before_action, _, before_modality = (previous or "").partition(" @")
    css = []
    if new:
        css.append("new")
    elif previous is not None and before_action == action and before_modality != modality:
        css.append("changed")
    if done:
        css.append("done")
    chip = (
        f" <span class='chip' style='background:{modality_colour(modality)}'>{_e(modality)}</span>"
        if modality
        else ""
    )
    attr = f" class='{' '.join(css)}'" if css else ""
    return f"<td{attr}>{_e(action)}{chip}</td>"


def timeline_html(run: RunLog, marks: Sequence[Impasse]) -> str:
    """The plan's versions side by side, steps in rows; changed cells outlined red, replanned dashed blue."""
    adopted = [(m.step, r) for m in marks for r in m.repairs if r.adopted]
    versions: list[tuple[str, tuple[str, ...], int, frozenset[int]]] = [
        ("original plan", run.plan, 0, frozenset())
    ]
    for step, r in adopted:
        assert r.plan is not None
        what = "reserve" if r.proactive else r.kind
        versions.append((f"after the {what} at step {step}", r.plan, step, frozenset(r.new_steps)))
    executed = list(run.summary.executed) if run.summary else []
    rows = max(len(v[1]) for v in versions)
    head = "<tr><th>step</th>" + "".join(f"<th>{_e(v[0])}</th>" for v in versions) + "<th>executed</th></tr>"
    body = []
    for i in range(rows):
        cells = [f"<td>{i}</td>"]
        for k, (_, plan, since, new) in enumerate(versions):
            prev = versions[k - 1][1] if k else None
            text = plan[i] if i < len(plan) else None
            before = prev[i] if prev is not None and i < len(prev) and i >= since else None
            cells.append(_cell(text, before, i in new, i < since))
        cells.append(f"<td>{_e(executed[i])}</td>" if i < len(executed) else "<td></td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return (
        "<h2>The plan</h2><p>Each column is the plan after a repair; modality as colour, a changed "
        "modality outlined in red, a step put in by a replan outlined in dashed blue, steps already executed "
        "when the version was made faded.</p><table class='timeline'>" + head + "".join(body) + "</table>"
    )


def steps_html(run: RunLog) -> str:
    rows = []
    for e in run.steps:
        what = []
        if e.failure is not None:
            what.append(_e(failure_words(e)))
        what.extend(_e(repair_words(r)) for r in e.repairs)
        if e.error:
            what.append(_e(f"environment error: {e.error}"))
        status = {"goal": "goal reached"}.get(e.status, e.status)
        css = " class='bad'" if e.status in ("partially-valid", "invalid") else ""
        rows.append(
            f"<tr data-step='{e.index}' data-status='{_a(e.status)}'><td>{e.index}</td><td{css}>{_e(status)}</td>"
            f"<td>{_e(e.executed or '')}</td><td>{'<br>'.join(what)}</td></tr>"
        )
    return (
        "<h2>Step by step</h2><table class='steps'><tr><th>step</th><th>prediction</th><th>executed</th>"
        "<th>failing condition and repair</th></tr>" + "".join(rows) + "</table>"
    )


# ------------------------------------------------------------------ ActS


def _acts_chart(rec: ActsRecord) -> svg.Chart:
    def series(key: str) -> tuple[tuple[float, float | None], ...]:
        out = []
        for s in rec.samples:
            t, v = s.get("t"), s.get(key)
            if isinstance(t, int | float):
                out.append((float(t), float(v) if isinstance(v, int | float) else None))
        return tuple(out)

    lines = (
        svg.Line("roll derivative", series("droll"), "#0072B2", markers=True),
        svg.Line("pitch derivative", series("dpitch"), "#E69F00", markers=True),
    )
    rules: list[svg.Rule] = []
    for name, limit in rec.limit.items():
        rules.extend(
            (
                svg.Rule(f"{name} limit +{number(limit)}", limit),
                svg.Rule(f"{name} limit −{number(limit)}", -limit),
            )
        )
    markers = [
        svg.Marker(
            float(c["t"]),
            "C",
            f"chronicle {c.get('name', '')} ({c.get('direction', '')})",
            "#CC79A7",
            "chronicle",
        )
        for c in rec.chronicles
        if isinstance(c.get("t"), int | float)
    ]
    markers += [
        svg.Marker(float(w["t"]), "S", f"switch {w.get('from', '')} → {w.get('to', '')}", "#009E73", "switch")
        for w in rec.switches
        if isinstance(w.get("t"), int | float)
    ]
    return svg.Chart(
        title=f"step {rec.step} {rec.action}: attitude derivatives against the invariant",
        x_label="time (s)",
        y_label="derivative (°/s)",
        lines=lines,
        rules=tuple(rules),
        markers=tuple(markers),
        attributes={"step": str(rec.step)},
    )


def acts_html(records: Sequence[ActsRecord]) -> str:
    if not records:
        return ""
    out = [
        "<h2>Durative steps under ActS</h2><p>Each drive's roll and pitch derivatives against the invariant's "
        "limits, the chronicles recognised (C) and the modality switches (S) on the time axis (thesis Fig. 9.7).</p>"
    ]
    for rec in records:
        chart = _acts_chart(rec)
        events = [
            f"t = {number(c.get('t'))} s: chronicle {c.get('name')} → {c.get('direction')}"
            for c in rec.chronicles
        ]
        events += [
            f"t = {number(w.get('t'))} s: modality {w.get('from')} → {w.get('to')}" for w in rec.switches
        ]
        progress = f", {number(100 * rec.progress, 3)} % done" if rec.progress is not None else ""
        if rec.violation:
            progress += f"; the invariant failed: {rec.violation}"
        out.append(
            f"<div class='figure acts'><h3>{_e(chart.title)}</h3>{svg.render(chart, ('plot', 'acts-plot'))}"
            f"{svg.legend(chart)}<p>Outcome: {_e(rec.outcome)}{progress}.</p><ul class='marks'>"
            + "".join(f"<li>{_e(t)}</li>" for t in events)
            + "</ul></div>"
        )
    return "".join(out)


# ------------------------------------------------------------------ the page


def _data_block(plots: Sequence[FluentPlot], marks: Sequence[Impasse], run: RunLog) -> str:
    doc = {
        "fluents": [plot_json(p, marks) for p in plots],
        "impasses": [m.step for m in marks],
        "acts": [{"step": a.step, "samples": list(a.samples)} for a in run.acts],
    }
    text = json.dumps(doc, sort_keys=True).replace("</", "<\\/")
    return f"<script type='application/json' id='report-data'>{text}</script>"


def render_run(run: RunLog) -> str:
    """The report of ``run`` as one HTML page."""
    marks = impasses(run)
    plots = fluent_plots(run)
    obs = observed(run)
    last = max(max(obs, default=0), len(run.plan))
    title = f"flexrr run: {run.domain or ''} {run.problem or ''}".strip()
    return (
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{_e(title)}</title><style>{STYLE}</style></head><body>"
        + header_html(run, marks)
        + glance_html(run, marks)
        + plots_html(plots, marks, last)
        + timeline_html(run, marks)
        + steps_html(run)
        + acts_html(run.acts)
        + _data_block(plots, marks, run)
        + "</body></html>\n"
    )


def run_report(events: Sequence[Mapping[str, Any]]) -> str:
    """The report of the run an event log tells (the events as :class:`flexrr.supervise.log.EventLog` keeps them)."""
    return render_run(parse(events))
