"""One PNG per figure of Ch. 7 and §8.5 (and Table 7.1), ours beside the thesis' stated values.

Drawn with matplotlib's object API on the Agg canvas (no pyplot, no global
state, no display needed). Each function takes the figure's spec, the rows
of its campaign and the stated-value checks, and writes one PNG:

* competence bars (Figs. 7.2, 7.4, 7.6): ours beside a hatched thesis bar
  wherever the text states the value;
* CPU-time histograms over the 7 intervals (Figs. 7.3, 7.5, 7.7);
* the §7.3/§7.4 histograms (Figs. 7.8-7.11): per length class, a bar
  stacked over the six buckets, beside the shares the text states;
* §8.5 curves per case, kernel vs scratch (Figs. 8.1-8.4);
* Table 7.1 as a table image.

A panel under the plot lists the thesis' stated values beside ours, or says
that the thesis gives the figure's shape only.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from flexrr.figures import summary
from flexrr.figures.compare import StatedCheck, config_label, describe, group_label, unit_of
from flexrr.figures.query import CampaignData
from flexrr.figures.thesis import BUCKET_LABELS, GROUPS, TABLE_7_1, TABLE_7_1_ROWS, FigureSpec, format_value

DPI = 110
SHAPE_ONLY = "thesis: shape only, values not stated in text"
#: The ReCon backends in the order the panels show them (others follow in the order of the rows).
BACKEND_ORDER = ("auto", "search", "smt", "milp", "portfolio")

COLOURS = {
    "flex-rr": "#c0392b",
    "flex-r": "#e69f00",
    "flex-replan": "#2c7bb6",
    "kernel": "#d7191c",
    "scratch": "#2c7bb6",
}
_CYCLE = ("#1b9e77", "#7570b3", "#e7298a", "#66a61e", "#a6761d", "#666666")
#: Very fast … very slow, then failure: green to red.
BUCKET_COLOURS = ("#1a9641", "#a6d96a", "#ffffbf", "#fdae61", "#f46d43", "#7f0000")


def colour(config: str, index: int = 0) -> str:
    """A configuration's colour, fixed for the thesis' names (FLEX-RR red, FLEX-REPLAN blue, as in Ch. 8)."""
    return COLOURS.get(config, _CYCLE[index % len(_CYCLE)])


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _title(fig: Figure, spec: FigureSpec, data: CampaignData) -> None:
    run = "smoke run" if data.smoke else "full run"
    fig.suptitle(
        f"Fig. {spec.number} — {spec.caption}\nflexrr ({run}, {len(data.runs)} rows) vs thesis {spec.section}"
    )


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, format="png", dpi=DPI)
    return path


def _ordered(configs: Sequence[str], preferred: Sequence[str]) -> list[str]:
    known = [c for c in preferred if c in configs]
    return known + [c for c in configs if c not in known]


def stated_panel(ax: Axes, checks: Sequence[StatedCheck], notes_if_none: str = SHAPE_ONLY) -> None:
    """A small table: each value the thesis states about the figure, with its source, beside ours."""
    ax.axis("off")
    if not checks:
        ax.text(0.5, 0.5, notes_if_none, ha="center", va="center", style="italic", transform=ax.transAxes)
        return
    rows = []
    for c in checks:
        unit = unit_of(c.key)
        ours = "–" if c.ours is None else format_value(c.ours, unit)
        rows.append(
            [describe(c.key), c.stated.label(), ours, "–" if c.n is None else str(c.n), c.stated.source]
        )
    table = ax.table(
        cellText=rows,
        colLabels=["quantity", "thesis (text)", "flexrr", "n", "source"],
        loc="center",
        cellLoc="left",
        colWidths=[0.5, 0.13, 0.11, 0.06, 0.2],
    )
    table.auto_set_font_size(False)
    table.set_fontsize(7.5)
    table.scale(1.0, 1.25)


# ---------------------------------------------------------------- §7.2


def competence_figure(
    spec: FigureSpec, data: CampaignData, checks: Sequence[StatedCheck], path: Path
) -> Path:
    """Figs. 7.2, 7.4, 7.6: the share of cases each configuration repaired, per test set, beside the thesis'."""
    configs = _ordered(data.configs(), ("flex-rr", "flex-r", "flex-replan"))
    stated = {c.key: c for c in checks}
    fig = _figure(8.5, 6.2)
    ax, panel = fig.subplots(2, 1, height_ratios=[3, 1])
    width = 0.8 / max(1, len(configs))
    for g, group in enumerate(spec.groups):
        for i, config in enumerate(configs):
            rate = summary.competence(data.runs, group, config)
            x = g + (i - (len(configs) - 1) / 2) * width
            value = rate.value
            ax.bar(
                x - width / 4,
                100 * (value or 0.0),
                width / 2,
                color=colour(config, i),
                label=config_label(config) if g == 0 else None,
            )
            ax.text(
                x - width / 4,
                100 * (value or 0.0) + 1,
                "–" if value is None else f"{100 * value:.0f}%\n{rate.successes}/{rate.total}",
                ha="center",
                va="bottom",
                fontsize=7,
            )
            check = stated.get(f"competence/{group}/{config}")
            if check is not None:
                s = check.stated
                mid = 100 * (s.low + s.high) / 2
                ax.bar(
                    x + width / 4,
                    mid,
                    width / 2,
                    color="white",
                    edgecolor=colour(config, i),
                    hatch="///",
                )
                ax.text(x + width / 4, mid + 1, s.label(), ha="center", va="bottom", fontsize=7)
    ax.set_xticks(range(len(spec.groups)), [group_label(g) for g in spec.groups])
    ax.set_ylabel("cases repaired (%)")
    ax.set_ylim(0, 132)
    ax.set_yticks(range(0, 101, 20))
    handles, _ = ax.get_legend_handles_labels()
    handles.append(Patch(facecolor="white", edgecolor="black", hatch="///", label="thesis (stated in text)"))
    ax.legend(handles=handles, loc="upper center", ncols=len(handles), fontsize=8, frameon=False)
    stated_panel(panel, checks)
    _title(fig, spec, data)
    return _save(fig, path)


def cpu_figure(spec: FigureSpec, data: CampaignData, checks: Sequence[StatedCheck], path: Path) -> Path:
    """Figs. 7.3, 7.5, 7.7: repaired cases per CPU-time interval, FLEX-RR vs FLEX-REPLAN, per test set."""
    present = data.configs()
    configs: list[str] = [c for c in ("flex-rr", "flex-replan") if c in present] or list(present)
    labels = summary.interval_labels()
    fig = _figure(10, 4.0 + 2.6 * len(spec.groups))
    axes = fig.subplots(len(spec.groups) + 1, 1, height_ratios=[3] * len(spec.groups) + [1.3])
    width = 0.8 / max(1, len(configs))
    for ax, group in zip(axes[:-1], spec.groups, strict=True):
        for i, config in enumerate(configs):
            counts = summary.cpu_histogram(data.runs, group, config)
            xs = [k + (i - (len(configs) - 1) / 2) * width for k in range(len(counts))]
            ax.bar(xs, counts, width, color=colour(config, i), label=config_label(config))
            for x, n in zip(xs, counts, strict=True):
                if n:
                    ax.text(x, n, str(n), ha="center", va="bottom", fontsize=7)
        ax.set_xticks(range(len(labels)), labels, fontsize=8)
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylabel("cases")
        ax.set_title(group_label(group), fontsize=9)
        ax.set_xlabel(
            "total CPU time of a case's repairs (interval edges: flexrr's, see the report)", fontsize=8
        )
    # one legend for every panel, in the same place
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside upper right", ncols=len(handles), fontsize=8, frameon=False)
    axes[-1].set_title("values the thesis states, beside flexrr's", fontsize=8)
    stated_panel(axes[-1], checks)
    _title(fig, spec, data)
    return _save(fig, path)


# ---------------------------------------------------------------- §7.3 / §7.4


def _thesis_bar(
    ax: Axes, x: float, width: float, klass: int, checks: Sequence[StatedCheck], backend: str
) -> bool:
    """The thesis' stated shares of one length class as a hatched bar: very fast from the bottom, failure on top."""
    drawn = False
    for c in checks:
        parts = c.key.split("/")
        if parts[2] != backend or parts[3] != str(klass):
            continue
        bucket = int(parts[4])
        s = c.stated
        mid = 100 * (s.low + s.high) / 2
        bottom = 0.0 if bucket == 0 else 100.0 - mid
        ax.bar(
            x, mid, width, bottom=bottom, color="white", edgecolor=BUCKET_COLOURS[bucket], hatch="xx", lw=1.2
        )
        if not s.exact:
            y = bottom + mid if bucket == 0 else bottom
            span = 100 * (s.high - s.low) / 2
            ax.errorbar(x, y, yerr=span, color="black", capsize=3, lw=1)
        ax.text(
            x,
            bottom + mid / 2,
            s.label(),
            ha="center",
            va="center",
            fontsize=6.5,
            rotation=90,
            bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.0},
        )
        drawn = True
    return drawn


def bucket_figure(spec: FigureSpec, data: CampaignData, checks: Sequence[StatedCheck], path: Path) -> Path:
    """Figs. 7.8-7.11: per DMAP-length class, the share of cases in each of §7.3's six time buckets.

    One panel per ReCon backend. Each class is a bar stacked over the
    buckets (very fast at the bottom, failure on top); where the text states
    a share for a class, a hatched "thesis" bar beside it shows that share.
    """
    runs = [r for r in data.runs if r.domain == spec.domain]
    backends = _ordered(list(dict.fromkeys(r.config for r in runs)), BACKEND_ORDER)
    fig = _figure(10, 1.6 + 3.4 * len(backends))
    axes = fig.subplots(len(backends), 1, squeeze=False)[:, 0]
    for ax, backend in zip(axes, backends, strict=True):
        shares = summary.bucket_shares(runs, spec.domain, backend)
        sizes = summary.class_sizes(runs, spec.domain, backend)
        labels = summary.class_labels(spec.domain, [r for r in runs if r.config == backend])
        has_thesis = any(c.key.split("/")[2] == backend for c in checks)
        offset = 0.2 if has_thesis else 0.0
        width = 0.38 if has_thesis else 0.7
        for k, row in enumerate(shares):
            bottom = 0.0
            for b, share in enumerate(row):
                ax.bar(
                    k - offset,
                    100 * share,
                    width,
                    bottom=bottom,
                    color=BUCKET_COLOURS[b],
                    edgecolor="black",
                    lw=0.3,
                    label=BUCKET_LABELS[b] if k == 0 else None,
                )
                bottom += 100 * share
            _thesis_bar(ax, k + offset, width, k, checks, backend)
        ticks = [f"{label}\n(n={n})" for label, n in zip(labels, sizes, strict=True)]
        ax.set_xticks(range(len(labels)), ticks, fontsize=8)
        ax.set_xlabel("DMAP length (actions)", fontsize=8)
        ax.set_ylabel("cases (%)")
        ax.set_ylim(0, 100)
        note = "left: flexrr; right, hatched: the shares the thesis states" if has_thesis else SHAPE_ONLY
        ax.set_title(f"backend '{backend}' — {note}", fontsize=9)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    if not backends:
        axes[0].text(0.5, 0.5, "no rows for this domain", ha="center", transform=axes[0].transAxes)
    _title(fig, spec, data)
    return _save(fig, path)


# ---------------------------------------------------------------- §8.5


def _kernel_configs(data: CampaignData, variant: str) -> list[str]:
    configs = list(dict.fromkeys(r.config for r in data.runs if r.variant == variant))
    return _ordered(configs, ("kernel", "kernel+", "scratch"))


def kernel_figure(spec: FigureSpec, data: CampaignData, checks: Sequence[StatedCheck], path: Path) -> Path:
    """Figs. 8.1-8.4: per problem, the mean CPU time (8.1, 8.2) or plan length (8.3, 8.4), kernel vs scratch."""
    what = "cpu" if spec.kind == "kernel-cpu" else "length"
    problems = summary.problems(data.runs, spec.variant)
    fig = _figure(9, 6.4)
    ax, panel = fig.subplots(2, 1, height_ratios=[3, 1])
    for i, config in enumerate(_kernel_configs(data, spec.variant)):
        points = summary.kernel_points(data.runs, spec.variant, config)
        xs = [k for k, p in enumerate(points) if getattr(p, what).value is not None]
        ys = [getattr(points[k], what).value for k in xs]
        ax.plot(xs, ys, marker="o", color=colour(config, i), label=config_label(config) + " (mean)")
        if what == "cpu":
            dots = [(k, c) for k, p in enumerate(points) for c in p.cpus]
            if dots:
                ax.scatter(
                    [d[0] for d in dots], [d[1] for d in dots], color=colour(config, i), alpha=0.3, s=12
                )
        for k, p in enumerate(points):
            if p.unsolved:
                ax.annotate(
                    f"{p.unsolved} unsolved",
                    (k, 1.0),
                    xycoords=("data", "axes fraction"),
                    color=colour(config, i),
                    fontsize=7,
                    ha="center",
                    va="top" if i == 0 else "bottom",
                )
    ax.set_xticks(range(len(problems)), problems)
    ax.set_xlabel("case (IPC problem; mean over its noise amounts)")
    if what == "cpu":
        ax.set_ylabel("replanning CPU time (s)")
        ys_all = [c for line in ax.get_lines() for c in line.get_ydata()]
        if ys_all and min(ys_all) > 0:
            ax.set_yscale("log")
        if any(c.key.startswith("kernel-max-cpu/") for c in checks):
            ax.axhline(1.0, color="black", ls="--", lw=0.8, label="thesis: kernel replanning always < 1 s")
    else:
        ax.set_ylabel("plan length (actions)")
    ax.legend(fontsize=8, loc="upper left")
    stated_panel(panel, checks)
    _title(fig, spec, data)
    return _save(fig, path)


# ---------------------------------------------------------------- Table 7.1


def table_cells(data: CampaignData) -> list[list[str]]:
    """Table 7.1's cells, ours then the thesis': ``0.912 (n=40) | thesis 0.907``."""
    cells: list[list[str]] = []
    for row, _ in TABLE_7_1_ROWS:
        line: list[str] = []
        for group, _ in GROUPS:
            mean = summary.stability(data.runs, group, row)
            ours = "–" if mean.value is None else f"{mean.value:.3f} (n={mean.n})"
            thesis = TABLE_7_1.get((row, group))
            line.append(f"{ours}\n" + (f"thesis {thesis.label()}" if thesis else "no value in the thesis"))
        cells.append(line)
    return cells


def table_7_1_figure(data: CampaignData, path: Path) -> Path:
    """Table 7.1 as a PNG: the mean stability per configuration and test set, ours above the thesis'."""
    fig = _figure(10, 3.2)
    ax = fig.subplots()
    ax.axis("off")
    table = ax.table(
        cellText=table_cells(data),
        rowLabels=[label for _, label in TABLE_7_1_ROWS],
        colLabels=[label for _, label in GROUPS],
        loc="center",
        cellLoc="center",
    )
    table.auto_set_font_size(False)
    table.set_fontsize(9)
    table.scale(1.0, 2.6)
    run = "smoke run" if data.smoke else "full run"
    fig.suptitle(
        f"Table 7.1 — The Stability measured for each domain\nflexrr ({run}) above, thesis §7.2.2 below"
    )
    return _save(fig, path)
