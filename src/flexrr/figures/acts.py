"""The figures of Ch. 9: Fig. 9.7 (roll derivative of one drive, ActS off / on) and Fig. 9.8 a-c (§9.6).

* ``fig9-7.png`` — the roll derivative over time during navigate(A, B) of the
  running example (:data:`flexrr.experiment.acts.FIG_9_7_TERRAIN` …), ActS off above and
  on below, with the ±5°/s limit of the invariant, the abort, and the
  instants ActS switched modality. It is simulated here (two drives, a
  fraction of a second), not read from the database.
* ``fig9-8.png`` — from the ``acts`` campaign of the results database:
  (a) success %, (b) progress %, (c) % of the path at reduced speed, against
  the noise degree; easy dashed, difficult solid; ActS off squares, on
  triangles — the thesis' conventions — with the thesis' statements of §9.6
  and what our data say of each beside the plots.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flexrr.experiment.acts import (
    CLAIMS,
    FIG_9_7_NOISE_CM,
    FIG_9_7_SEED,
    FIG_9_7_TERRAIN,
    aggregate,
    claim_checks,
    example_drive,
)
from flexrr.experiment.row import RunRow
from flexrr.experiment.store import decode_row

DPI = 110
FIG_9_7_PNG = "fig9-7.png"
FIG_9_8_PNG = "fig9-8.png"
THESIS_9_7 = (
    "thesis (§9.5.1): with ActS off the drive is stopped by the invariant on the roll derivative (5°/s); "
    "with ActS on, hazardous-terrain is recognised, the speed is reduced (at t = 87 s there) and B is reached"
)


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def fig_9_7(path: Path) -> Path:
    """Fig. 9.7: the roll derivative of the running example's drive, ActS off (above) and on (below)."""
    fig = _figure(8.5, 6.5)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, acts_on in zip(axes, (False, True), strict=True):
        record = example_drive(acts_on)
        t = [s.t for s in record.samples]
        ax.plot(t, [s.droll for s in record.samples], color="#2c7bb6", lw=1.2, label="d roll (°/s)")
        limit = record.limit.get("roll-derivative", 5.0)
        for y in (limit, -limit):
            ax.axhline(y, color="#c0392b", ls="--", lw=1)
        for when, old, new in record.switches:
            ax.axvline(when, color="#e69f00", lw=1.5)
            ax.annotate(
                f"{old}→{new}", (when, limit * 0.85), fontsize=8, xytext=(3, 0), textcoords="offset points"
            )
        if record.outcome == "aborted":
            ax.plot([t[-1]], [record.samples[-1].droll], "x", color="#c0392b", ms=10, mew=2)
            ax.annotate("abort", (t[-1], record.samples[-1].droll), xytext=(5, 5), textcoords="offset points")
        state = f"{record.outcome}, {100 * record.progress:.0f} % of the path"
        ax.set_title(f"ActS {'on' if acts_on else 'off'}: {state}", fontsize=10)
        ax.set_ylabel("roll derivative (°/s)")
        ax.set_ylim(-limit * 1.5, limit * 1.5)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(
        f"Fig. 9.7 — roll derivative during navigate(A, B): ActS off above, on below\n"
        f"({FIG_9_7_TERRAIN}, {FIG_9_7_NOISE_CM:g} cm DEM error, seed {FIG_9_7_SEED}; "
        "limit ±5°/s dashed, modality switches orange)"
    )
    fig.text(0.01, 0.0, THESIS_9_7, fontsize=7, wrap=True)
    fig.savefig(path, format="png", dpi=DPI)
    return path


def campaign_rows(db: str | Path, smoke: bool) -> tuple[list[RunRow], bool] | None:
    """The ``acts`` rows of the database (the full run unless only a smoke run exists, or ``smoke``)."""
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        conn.row_factory = sqlite3.Row
        found = {
            bool(r[0])
            for r in conn.execute("SELECT DISTINCT smoke FROM runs WHERE campaign = 'acts'").fetchall()
        }
        if not found:
            return None
        use = (smoke and True in found) or False not in found  # the smoke run, or the full one
        rows = conn.execute(
            "SELECT * FROM runs WHERE campaign = 'acts' AND smoke = ?",
            (int(use),),
        ).fetchall()
    except sqlite3.Error:
        return None
    finally:
        conn.close()

    try:
        out = [decode_row({k: r[k] for k in r.keys()}) for r in rows]  # noqa: SIM118 - sqlite3.Row
    except ValueError:
        return None
    return out, use


def fig_9_8(path: Path, rows: list[RunRow], smoke: bool) -> Path:
    """Fig. 9.8 a-c: success, progress and slowed % against the noise, per class and ActS off / on."""
    table = aggregate(rows)
    fig = _figure(13, 6.2)
    grid = fig.add_gridspec(2, 3, height_ratios=(3, 1.3))
    panels = (
        ("success", "(a) success %"),
        ("progress", "(b) progress %"),
        ("slowed", "(c) % at reduced speed"),
    )
    for k, (metric, title) in enumerate(panels):
        ax = fig.add_subplot(grid[0, k])
        for kind, style in (("easy", "--"), ("difficult", "-")):
            for config, marker, colour in (("acts-off", "s", "#2c7bb6"), ("acts-on", "^", "#c0392b")):
                points = sorted(
                    (key[0] * 100, getattr(v, metric))
                    for key, v in table.items()
                    if key[1:] == (kind, config)
                )
                if metric == "slowed" and config == "acts-off":
                    continue
                if points:
                    xs, ys = zip(*points, strict=True)
                    label = f"{kind}, ActS {'on' if config == 'acts-on' else 'off'}"
                    ax.plot(xs, ys, ls=style, marker=marker, color=colour, label=label)
        ax.set_title(title)
        ax.set_xlabel("DEM noise σ (cm)")
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=8)
    text = fig.add_subplot(grid[1, :])
    text.axis("off")
    checks = {c.kind: c for c in claim_checks(table)}
    lines = []
    for claim in CLAIMS:
        lines.append(f"thesis: {claim}")
    for kind, c in checks.items():
        lines.append(
            f"ours, {kind}: success gain by degree (pp) {c.success_gain_pp}; gain at every degree: "
            f"{'yes' if c.success_gain_every_degree else 'no'} (progress: "
            f"{'yes' if c.progress_gain_every_degree else 'no'}); slowed % {c.slowed_pct}"
        )
    text.text(0, 1, "\n".join(lines), va="top", fontsize=8, family="monospace")
    drives = sum(v.drives for v in table.values())
    fig.suptitle(
        f"Fig. 9.8 — ActS results (§9.6), flexrr {'smoke' if smoke else 'full'} run: {drives} drives"
    )
    fig.savefig(path, format="png", dpi=DPI)
    return path


def draw(db: str | Path, out: Path, *, smoke: bool = False) -> tuple[list[Path], list[tuple[str, str]]]:
    """Write Fig. 9.7 and, when the database holds the ``acts`` campaign, Fig. 9.8: (files, skipped)."""
    files = [fig_9_7(out / FIG_9_7_PNG)]
    found = campaign_rows(db, smoke)
    if found is None:
        return files, [("Fig. 9.8", "the 'acts' campaign is not in the database")]
    rows, used_smoke = found
    files.append(fig_9_8(out / FIG_9_8_PNG, rows, used_smoke))
    return files, []
