"""``index.html``: every figure and Table 7.1 with what was run, how, and how it compares with the thesis.

The page is static (no scripts, no external assets): for each campaign, an
explanation of the experiment (from :data:`flexrr.figures.thesis.EXPERIMENTS`),
the exact command, versions and wall time from the ``campaigns`` table, the
outcome counts, then each figure with the thesis' statements about it, its
stated values beside ours, and one sentence for each ordering the thesis
claims — saying so wherever ours points the other way.
"""

from __future__ import annotations

import html
import math
import re
import statistics
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from flexrr.experiment.store import CampaignInfo
from flexrr.figures import summary
from flexrr.figures.compare import (
    MIN_CASES,
    OrderingCheck,
    StatedCheck,
    Verdict,
    config_label,
    describe,
    unit_of,
)
from flexrr.figures.query import CAMPAIGNS, CampaignData
from flexrr.figures.thesis import (
    EXPERIMENT_BY_CAMPAIGN,
    FIGURES,
    GROUPS,
    TABLE_7_1,
    TABLE_7_1_ROWS,
    THESIS,
    FigureSpec,
    format_value,
)

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
td, th { border: 1px solid #bbb; padding: 0.25em 0.55em; vertical-align: top; }
th { background: #f0f0f0; }
code { background: #f4f4f4; padding: 0.1em 0.3em; }
img { max-width: 100%; border: 1px solid #ddd; }
.missing { color: #8a4b00; }
.reversed { color: #b00020; font-weight: bold; }
.equal { color: #7a6000; }
.agrees { color: #1b6e1b; }
.few { color: #555; }
small { color: #555; }
"""


@dataclass(frozen=True, slots=True)
class Rendered:
    """A figure as the report shows it: its spec, the file written (``None`` when skipped) and why skipped."""

    spec: FigureSpec
    filename: str | None
    stated: Sequence[StatedCheck]
    skipped: str | None = None


def _e(text: object) -> str:
    """Text content, escaped (quotes kept as they are, for readability)."""
    return html.escape(str(text), quote=False)


def _a(text: object) -> str:
    """An attribute value, escaped for a single-quoted attribute."""
    return html.escape(str(text), quote=True)


_ABSOLUTE = re.compile(r"(?<![\w.])/(?:[^\s/'\"]+/)+([^\s/'\"]+)")


def without_paths(text: str) -> str:
    """``text`` with every absolute path cut to its last part (a page must not show the machine's folders)."""
    return _ABSOLUTE.sub(r"\1", text)


def _info_html(info: CampaignInfo | None, smoke: bool) -> str:
    if info is None:
        return "<p class='missing'>No <code>campaigns</code> row: the command and versions are unknown.</p>"
    versions = ", ".join(f"{_e(k)} {_e(v)}" for k, v in info.versions.items()) or "not recorded"
    state = (
        f"finished {_e(info.finished_at)}, wall time {info.wall_s:.1f} s"
        if info.complete and info.wall_s is not None
        else (
            "finished " + _e(info.finished_at)
            if info.complete
            else "<b>incomplete</b> (running, or killed: rerun the command to resume)"
        )
    )
    return (
        f"<p>Command ({'smoke' if smoke else 'full'} run): <code>{_e(without_paths(info.command))}</code><br>"
        f"Budget scale: {info.budget_scale:g} · started {_e(info.started_at)} · {state}<br>"
        f"Versions: {versions}</p>"
    )


def _outcomes_html(data: CampaignData) -> str:
    counts = Counter((r.config, r.outcome) for r in data.runs)
    outcomes = sorted({o for _, o in counts})
    head = "".join(f"<th>{_e(o)}</th>" for o in outcomes)
    body = "".join(
        f"<tr><td>{_e(c)}</td>"
        + "".join(f"<td>{counts[(c, o)]}</td>" for o in outcomes)
        + f"<td>{sum(counts[(c, o)] for o in outcomes)}</td></tr>"
        for c in data.configs()
    )
    return f"<table><tr><th>configuration</th>{head}<th>rows</th></tr>{body}</table>"


def _cell(value: float | None, unit: str) -> str:
    return "–" if value is None else _e(format_value(value, unit))


def _ratio(high: float | None, low: float | None) -> str:
    if high is None or low is None or low <= 0 or not math.isfinite(high):
        return "–"
    ratio = high / low
    return f"{ratio:.0f}×" if ratio >= 10 else f"{ratio:.2g}×"


def competence_headline_html(data: CampaignData) -> str:
    """Per §7.2 test set: competence, median repair CPU (and FLEX-REPLAN/FLEX-RR ratio), mean stability."""
    configs = [c for c in ("flex-rr", "flex-r", "flex-replan") if c in data.configs()]
    head = (
        "<tr><th>test set</th>"
        + "".join(f"<th>{_e(config_label(c))} competence</th>" for c in configs)
        + "".join(f"<th>{_e(config_label(c))} median repair CPU</th>" for c in configs)
        + "<th>FLEX-REPLAN / FLEX-RR median CPU</th><th>FLEX-RR stability</th><th>FLEX-REPLAN stability</th></tr>"
    )
    rows = []
    for group, label in GROUPS:
        if not summary.in_group(data.runs, group):
            continue
        rates = [summary.competence(data.runs, group, c) for c in configs]
        cpus = {c: summary.median_repair_cpu(data.runs, group, c) for c in configs}
        rows.append(
            f"<tr><td>{_e(label)}</td>"
            + "".join(
                f"<td>{_cell(r.value, '%')} <small>({r.successes}/{r.total})</small></td>" for r in rates
            )
            + "".join(f"<td>{_cell(cpus[c], 's')}</td>" for c in configs)
            + f"<td>{_ratio(cpus.get('flex-replan'), cpus.get('flex-rr'))}</td>"
            + f"<td>{_cell(summary.stability(data.runs, group, 'flex-rr').value, '')}</td>"
            + f"<td>{_cell(summary.stability(data.runs, group, 'flex-replan').value, '')}</td></tr>"
        )
    return (
        f"<table class='headline'>{head}{''.join(rows)}</table>"
        "<p><small>Competence: the share of cases whose run reached the goal. Median repair CPU: over every "
        "repair (one impasse, with all the ReCon and Replan calls it took) of every case, failed ones included; "
        "a job killed at its hard limit counts as one repair of infinite time. Stability: the mean over the "
        "repaired cases (Table 7.1).</small></p>"
    )


#: The §7.2 campaign on the generators' own bounds (``flexrr bench competence --suite tight``).
TIGHT = "competence-tight"
_CONFIGS_7_2 = ("flex-rr", "flex-r", "flex-replan")


def _thesis_competence() -> dict[str, str]:
    """The competence values the thesis states, by metric key (``competence/zenotravel/flex-rr`` → ``100 %``)."""
    return {k: v.label() for spec in FIGURES for k, v in spec.stated.items() if k.startswith("competence/")}


def suites_html(slack: CampaignData | None, tight: CampaignData | None) -> str:
    """§7.2 on both suites side by side: competence per test set and configuration, with n, beside the thesis'."""
    if tight is None:
        return (
            "<p><small>Only the slack suite is in the database; <code>flexrr bench competence --suite tight</code> "
            "(same <code>--db</code>) adds the generators' own bounds, shown beside it here.</small></p>"
        )
    suites = [(name, d) for name, d in (("slack bounds", slack), ("generators' tight bounds", tight)) if d]
    thesis = _thesis_competence()
    head = "<tr><th rowspan='2'>test set</th>" + "".join(
        f"<th colspan='{len(_CONFIGS_7_2)}'>{_e(name)}{' (smoke)' if d.smoke else ''}</th>"
        for name, d in suites
    )
    head += f"<th colspan='{len(_CONFIGS_7_2)}'>thesis</th></tr><tr>"
    head += (
        "".join(f"<th>{_e(config_label(c))}</th>" for _ in range(len(suites) + 1) for c in _CONFIGS_7_2)
        + "</tr>"
    )
    rows = []
    for group, label in GROUPS:
        cells = []
        for _, d in suites:
            for c in _CONFIGS_7_2:
                r = summary.competence(d.runs, group, c)
                cells.append(f"<td>{_cell(r.value, '%')} <small>({r.successes}/{r.total})</small></td>")
        cells += [f"<td>{_e(thesis.get(f'competence/{group}/{c}', '–'))}</td>" for c in _CONFIGS_7_2]
        rows.append(f"<tr><td>{_e(label)}</td>{''.join(cells)}</tr>")
    return (
        "<h3 id='suites'>§7.2 on both suites</h3><p>The slack suite re-draws the goals' bounds so that a "
        "reconfiguration meets them with room for the noise; the tight suite keeps the generators' own bounds, "
        "where once the noise has eaten the gap only a replan (or nothing) can reach the goal. Where FLEX-R "
        "equals FLEX-RR, reconfiguration alone suffices; where FLEX-R falls below it, the replanner earns its "
        "place, as in the thesis' FLEX-R &lt; FLEX-RR rows.</p>"
        f"<table class='suites'>{head}{''.join(rows)}</table>"
    )


def buckets_headline_html(data: CampaignData) -> str:
    """Per domain and backend (§7.3/§7.4): cases, share answered within the limit, share very fast, median time."""
    rows = []
    for domain in summary.domains_of(data.runs):
        for backend in dict.fromkeys(r.config for r in data.runs if r.domain == domain):
            shares = summary.overall_shares(data.runs, domain, backend) or []
            times = [
                r.seconds
                for r in data.runs
                if r.domain == domain and r.config == backend and r.seconds is not None
            ]
            n = sum(1 for r in data.runs if r.domain == domain and r.config == backend)
            rows.append(
                f"<tr><td>{_e(domain)}</td><td>{_e(backend)}</td><td>{n}</td>"
                f"<td>{_cell(1 - shares[-1] if shares else None, '%')}</td><td>{_cell(shares[0] if shares else None, '%')}</td>"
                f"<td>{_cell(statistics.median(times) if times else None, 's')}</td></tr>"
            )
    return (
        "<table class='headline'><tr><th>domain</th><th>backend</th><th>cases</th><th>success (answer within the "
        "limit)</th><th>very fast (≤ 100 ms)</th><th>median time</th></tr>" + "".join(rows) + "</table>"
    )


def kernel_headline_html(data: CampaignData) -> str:
    """Per §8.5 variant and configuration: solved instances, mean CPU and mean plan length over the cases."""
    rows = []
    for variant in dict.fromkeys(r.variant for r in data.runs):
        for config in dict.fromkeys(r.config for r in data.runs if r.variant == variant):
            mine = [r for r in data.runs if r.variant == variant and r.config == config]
            solved = sum(r.outcome == summary.KERNEL_SOLVED for r in mine)
            rows.append(
                f"<tr><td>{_e(variant)}</td><td>{_e(config_label(config))}</td><td>{solved}/{len(mine)}</td>"
                f"<td>{_cell(summary.kernel_mean(data.runs, variant, config, 'cpu'), 's')}</td>"
                f"<td>{_cell(summary.kernel_mean(data.runs, variant, config, 'length'), '')}</td></tr>"
            )
    return (
        "<table class='headline'><tr><th>variant</th><th>configuration</th><th>solved</th><th>mean CPU</th>"
        "<th>mean plan length</th></tr>" + "".join(rows) + "</table>"
    )


HEADLINES = {
    "competence": competence_headline_html,
    "scaling": buckets_headline_html,
    "optimise": buckets_headline_html,
    "kernel-replanning": kernel_headline_html,
}


def _stated_html(checks: Sequence[StatedCheck]) -> str:
    if not checks:
        return "<p><small>The thesis' text states no number for this figure (shape only).</small></p>"
    rows = []
    for c in checks:
        ours = "–" if c.ours is None else format_value(c.ours, unit_of(c.key))
        match = {True: "in range", False: "outside", None: "not measured"}[c.matched]
        if c.few and c.ours is not None:
            match = f"too few cases to judge (fewer than {MIN_CASES})"
        rows.append(
            f"<tr><td>{_e(describe(c.key))}</td><td>{_e(c.stated.label())}</td><td>{_e(ours)}</td>"
            f"<td>{'–' if c.n is None else c.n}</td>"
            f"<td>{match}</td><td><small>{_e(c.stated.source)}: “{_e(c.stated.quote)}”</small></td></tr>"
        )
    return (
        "<table><tr><th>quantity</th><th>thesis</th><th>flexrr</th><th>n</th><th>verdict</th><th>source</th></tr>"
        + "".join(rows)
        + "</table>"
    )


def _orderings_html(checks: Sequence[OrderingCheck]) -> str:
    shown = [c for c in checks if c.verdict is not Verdict.MISSING]
    if not shown:
        return ""
    items = "".join(f"<li class='{_a(c.verdict.value)}'>{_e(c.sentence())}</li>" for c in shown)
    return f"<ul>{items}</ul>"


def _figure_html(r: Rendered, orderings: Sequence[OrderingCheck]) -> str:
    spec = r.spec
    notes = "".join(f"<li>{_e(n)}</li>" for n in spec.notes)
    head = f"<h3 id='fig{_a(spec.number)}'>Fig. {_e(spec.number)} — {_e(spec.caption)} <small>({_e(spec.section)})</small></h3>"
    if r.filename is None:
        return head + f"<p class='missing'>Skipped: {_e(r.skipped)}</p>"
    mine = [c for c in orderings if c.ordering.where == f"Fig. {spec.number}"]
    return (
        head
        + f"<figure><img src='{_a(r.filename)}' alt='Fig. {_a(spec.number)}'></figure>"
        + f"<p><b>What the thesis says:</b></p><ul>{notes}</ul>"
        + _stated_html(r.stated)
        + _orderings_html(mine)
    )


def table_7_1_html(data: CampaignData) -> str:
    """Table 7.1 as HTML: each cell our mean stability (with its count) above the thesis' value."""
    head = "".join(f"<th>{_e(label)}</th>" for _, label in GROUPS)
    rows = []
    for row, label in TABLE_7_1_ROWS:
        cells = []
        for group, _ in GROUPS:
            mean = summary.stability(data.runs, group, row)
            thesis = TABLE_7_1.get((row, group))
            ours = "–" if mean.value is None else f"{mean.value:.3f} <small>(n={mean.n})</small>"
            value = "" if mean.value is None else f" data-value='{mean.value!r}'"
            cells.append(
                f"<td data-row='{row}' data-group='{group}'{value}>{ours}<br>"
                f"<small>{'thesis ' + _e(thesis.label()) if thesis else 'no value in the thesis'}</small></td>"
            )
        rows.append(f"<tr><th>{_e(label)}</th>{''.join(cells)}</tr>")
    return f"<table id='table-7-1'><tr><th></th>{head}</tr>{''.join(rows)}</table>"


def _experiment_html(
    campaign: str,
    data: CampaignData | None,
    figures: Sequence[Rendered],
    orderings: Sequence[OrderingCheck],
    table_png: str | None,
) -> str:
    exp = EXPERIMENT_BY_CAMPAIGN[campaign]
    parts = [
        f"<h2 id='{_a(campaign)}'>{_e(exp.section)} — {_e(exp.title)}</h2>",
        f"<p>{_e(exp.what)}</p>",
        f"<p><b>Configurations:</b> {_e(exp.configs)}<br><b>Thesis budgets:</b> {_e(exp.budgets)}"
        + (
            f"<br><b>Budgets here:</b> the thesis' × {data.info.budget_scale:g}"
            if data is not None and data.info is not None and campaign != "kernel-replanning"
            else ""
        )
        + "</p>",
    ]
    if data is None:
        parts.append(
            f"<p class='missing'>This campaign is not in the database: run <code>{_e(exp.bench)}</code> "
            f"(or <code>{_e(exp.bench)} --smoke</code>) with the same <code>--db</code> to add it.</p>"
        )
    else:
        parts.append(_info_html(data.info, data.smoke))
        parts.append("<p><b>Outcomes:</b></p>" + _outcomes_html(data))
        parts.append("<p><b>Headline numbers:</b></p>" + HEADLINES[campaign](data))
    for r in figures:
        parts.append(_figure_html(r, orderings))
    if campaign == "competence":
        parts.append(
            "<h3 id='table7.1'>Table 7.1 — The Stability measured for each domain <small>(§7.2.2)</small></h3>"
        )
        if data is None:
            parts.append("<p class='missing'>Skipped: the competence campaign is not in the database.</p>")
        else:
            parts.append(table_7_1_html(data))
            if table_png:
                parts.append(f"<figure><img src='{_a(table_png)}' alt='Table 7.1'></figure>")
            mine = [c for c in orderings if c.ordering.where == "Table 7.1"]
            parts.append(_orderings_html(mine))
    return "\n".join(parts)


_ORDERING_VERDICT = {
    Verdict.AGREES: "agrees",
    Verdict.REVERSED: "disagrees in direction",
    Verdict.EQUAL: "no difference",
    Verdict.FEW: "too few cases to judge",
    Verdict.MISSING: "not measured",
}


def _stated_verdict(c: StatedCheck) -> tuple[str, str]:
    if c.ours is None:
        return "not measured", "missing"
    if c.few:
        return "too few cases to judge", "few"
    return ("in range", "agrees") if c.matched else ("outside", "reversed")


def _check_rows(where: str, stated: Sequence[StatedCheck], orderings: Sequence[OrderingCheck]) -> list[str]:
    rows = []
    for c in stated:
        ours = "–" if c.ours is None else format_value(c.ours, unit_of(c.key))
        verdict, css = _stated_verdict(c)
        rows.append(
            f"<td>{_e(describe(c.key))}</td><td>{_e(c.stated.label())}</td><td>{_e(ours)}</td>"
            f"<td>{'–' if c.n is None else c.n}</td><td class='{css}'>{verdict}</td>"
        )
    for o in orderings:
        unit = unit_of(o.greater_key)
        values = " vs ".join("–" if v is None else format_value(v, unit) for v in (o.greater, o.lesser))
        css = "few" if o.verdict is Verdict.FEW else o.verdict.value
        rows.append(
            f"<td>{_e(o.ordering.claim)}</td><td>claimed</td><td>{_e(values)}</td>"
            f"<td>{'–' if o.n is None else o.n}</td><td class='{_a(css)}'>{_ORDERING_VERDICT[o.verdict]}</td>"
        )
    return rows


def summary_table_html(figures: Sequence[Rendered], orderings: Sequence[OrderingCheck]) -> str:
    """One table of every figure and table of Ch. 7-9: each value or ordering the thesis states, ours, n, verdict."""
    body = []
    items = [
        (f"Fig. {r.spec.number}", f"fig{r.spec.number}", r.spec.caption, r.stated, r.skipped) for r in figures
    ]
    items.insert(
        next((k for k, r in enumerate(figures) if r.spec.campaign != "competence"), len(figures)),
        ("Table 7.1", "table7.1", "The Stability measured for each domain", (), None),
    )
    for where, anchor, caption, stated, skipped in items:
        mine = [o for o in orderings if o.ordering.where == where]
        empty = f"skipped: {skipped}" if skipped else "the thesis gives the shape only: no value to compare"
        rows = _check_rows(where, stated, mine) or [f"<td colspan='5'><small>{_e(empty)}</small></td>"]
        head = f"<td rowspan='{len(rows)}'><a href='#{_a(anchor)}'>{_e(where)}</a><br><small>{_e(caption)}</small></td>"
        body.append(f"<tr>{head}{rows[0]}</tr>" + "".join(f"<tr>{r}</tr>" for r in rows[1:]))
    body.append(
        "<tr><td><a href='#ch9'>Figs. 9.7, 9.8</a><br><small>ActS (§9.5.1, §9.6)</small></td><td colspan='5'>"
        "<small>the thesis states its claims in words only: they are printed beside our values in the figures "
        "below (Fig. 9.8 needs the campaign <code>flexrr bench acts</code>); a run under ActS gets the "
        "shape of Fig. 9.7 in its run report (<code>flexrr report</code>)</small></td></tr>"
    )
    return (
        "<h2 id='summary'>Every figure and table, ours beside the thesis'</h2>"
        f"<p><small>n: the cases behind our value (the smaller side of an ordering); below {MIN_CASES} no verdict "
        "is given.</small></p><table class='summary'><tr><th>figure</th><th>what the thesis states</th>"
        "<th>thesis</th><th>flexrr</th><th>n</th><th>verdict</th></tr>" + "".join(body) + "</table>"
    )


def chapter_9_html(images: Sequence[str]) -> str:
    """The ActS section: Fig. 9.7 (simulated here) and, when the acts campaign ran, Fig. 9.8."""
    shown = "".join(
        f"<p><img src='{_a(name)}' alt='{_e(name)}' style='max-width:100%'></p>" for name in images
    )
    missing = (
        ""
        if any("9-8" in n for n in images)
        else (
            "<p>Fig. 9.8 is not drawn: the database holds no <code>acts</code> campaign (<code>flexrr bench "
            "acts</code>).</p>"
        )
    )
    return f"<h2 id='ch9'>Ch. 9 — ActS: Figs. 9.7 and 9.8</h2>{shown}{missing}"


def _summary_row(campaign: str, data: CampaignData | None) -> str:
    anchor = "suites" if campaign == TIGHT else campaign
    link = f"<td><a href='#{_a(anchor)}'>{_e(campaign)}</a></td>"
    if data is None:
        return f"<tr>{link}<td colspan='3' class='missing'>not in the database</td></tr>"
    state = "complete" if data.info is not None and data.info.complete else "incomplete"
    return f"<tr>{link}<td>{'smoke' if data.smoke else 'full'}</td><td>{len(data.runs)}</td><td>{state}</td></tr>"


def index_html(
    db: str,
    data: Mapping[str, CampaignData],
    figures: Sequence[Rendered],
    orderings: Sequence[OrderingCheck],
    table_png: str | None,
    chapter_9: Sequence[str] = (),
) -> str:
    """The whole report page; ``chapter_9`` names the Ch. 9 images drawn beside it (Figs. 9.7, 9.8)."""
    reversed_ = [c for c in orderings if c.verdict is Verdict.REVERSED]
    few = sum(c.verdict is Verdict.FEW for c in orderings)
    summary_rows = "".join(_summary_row(c, data.get(c)) for c in CAMPAIGNS)
    disagreements = (
        "<ul>" + "".join(f"<li class='reversed'>{_e(c.sentence())}</li>" for c in reversed_) + "</ul>"
        if reversed_
        else "<p>None: no ordering the thesis claims is reversed by the rows of this database.</p>"
    )
    sections = "\n".join(
        _experiment_html(
            campaign,
            data.get(campaign),
            [r for r in figures if r.spec.campaign == campaign],
            orderings,
            table_png if campaign == "competence" else None,
        )
        for campaign in CAMPAIGNS
    )
    if "competence" in data or TIGHT in data:  # §7.2 on both suites, before the next campaign
        both = suites_html(data.get("competence"), data.get(TIGHT))
        cut = sections.find("<h2 id='scaling'>")
        sections = sections + both if cut < 0 else sections[:cut] + both + "\n" + sections[cut:]
    if TIGHT in data:
        summary_rows += _summary_row(TIGHT, data[TIGHT])
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>flexrr: Chapters 7 to 9 of the thesis, reproduced</title>
<style>{STYLE}</style></head><body>
<h1>flexrr: Chapters 7 to 9 of the thesis, reproduced</h1>
<p>Each figure and table of Ch. 7, §8.5 and Ch. 9, drawn from <code>{_e(Path(db).name)}</code> by <code>flexrr figures</code>,
beside the values the thesis' text states ({_e(THESIS)}). Where the text gives only a plot, the figure says so;
nothing is read off the thesis' plots.</p>
<table><tr><th>campaign</th><th>run</th><th>rows</th><th>state</th></tr>{summary_rows}</table>
{summary_table_html(figures, orderings)}
<h2>Where our numbers disagree with the thesis in direction</h2>
<p><small>A verdict needs at least {MIN_CASES} cases on each side; below that a check says
"too few cases to judge" and gives n. {few} check(s) have too few cases here.</small></p>
{disagreements}
{sections}
{chapter_9_html(chapter_9)}
</body></html>
"""
