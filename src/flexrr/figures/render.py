"""Draw every figure and write the report: the one entry point of ``flexrr figures``.

Reads the database (:mod:`flexrr.figures.query`), computes the metrics
(:mod:`flexrr.figures.summary`), checks them against the thesis
(:mod:`flexrr.figures.compare`), writes one PNG per figure whose campaign
has rows (:mod:`flexrr.figures.plots`) and ``index.html``
(:mod:`flexrr.figures.report`). A figure whose campaign is missing is
skipped and the report says so; that is not an error.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from flexrr.errors import UsageError
from flexrr.figures import acts as acts_figures
from flexrr.figures import plots, query, summary
from flexrr.figures.compare import StatedCheck, expand, ordering_checks, stated_checks
from flexrr.figures.query import CampaignData
from flexrr.figures.report import Rendered, index_html
from flexrr.figures.thesis import FIGURES, ORDERINGS, FigureSpec

TABLE_7_1_PNG = "table7-1.png"
INDEX = "index.html"

Draw = Callable[[FigureSpec, CampaignData, Sequence[StatedCheck], Path], Path]

#: Figure kind -> the function that draws it.
DRAWERS: dict[str, Draw] = {
    "competence": plots.competence_figure,
    "cpu": plots.cpu_figure,
    "buckets": plots.bucket_figure,
    "kernel-cpu": plots.kernel_figure,
    "kernel-length": plots.kernel_figure,
}


@dataclass(frozen=True, slots=True)
class Result:
    """What :func:`render` wrote: the files (PNGs, then ``index.html``) and the figures it skipped, with why."""

    files: tuple[Path, ...]
    skipped: tuple[tuple[str, str], ...]
    campaigns: dict[str, bool]


def _backends(data: dict[str, CampaignData]) -> list[str]:
    names: dict[str, None] = {}
    for campaign in ("scaling", "optimise"):
        if campaign in data:
            names.update(dict.fromkeys(data[campaign].configs()))
    return list(names)


def _skip_reason(spec: FigureSpec, data: dict[str, CampaignData]) -> str | None:
    d = data.get(spec.campaign)
    if d is None:
        return f"the '{spec.campaign}' campaign is not in the database"
    if not d.runs:
        return f"the '{spec.campaign}' campaign has no rows yet"
    if spec.kind == "buckets" and not any(r.domain == spec.domain for r in d.runs):
        return f"the '{spec.campaign}' campaign has no {spec.domain} rows"
    if spec.kind in ("competence", "cpu") and not any(summary.group_of(r) in spec.groups for r in d.runs):
        return f"the '{spec.campaign}' campaign has no rows for {', '.join(spec.groups)}"
    if spec.kind.startswith("kernel-") and not any(r.variant == spec.variant for r in d.runs):
        return f"the '{spec.campaign}' campaign has no '{spec.variant}' rows"
    return None


def render(db: str | Path, out_dir: str | Path, *, smoke: bool = False) -> Result:
    """Write the PNGs of Figs. 7.2-7.11, 8.1-8.4 and Table 7.1, and ``index.html``, into ``out_dir``.

    Raises :class:`~flexrr.figures.query.ResultsError` when ``db`` is not a
    flexrr results database and :class:`~flexrr.errors.UsageError` when the
    output folder cannot be written.
    """
    data = query.load(db, smoke=smoke)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create {out_dir}: {exc.strerror}") from None
    metrics = summary.metrics(data)
    backends = _backends(data)
    sizes = summary.sample_sizes(data, _keys(metrics, backends))
    files: list[Path] = []
    rendered: list[Rendered] = []
    skipped: list[tuple[str, str]] = []
    for spec in FIGURES:
        checks = stated_checks(spec, metrics, backends, sizes)
        reason = _skip_reason(spec, data)
        if reason is not None:
            rendered.append(Rendered(spec, None, checks, reason))
            skipped.append((f"Fig. {spec.number}", reason))
            continue
        files.append(_draw(spec, data[spec.campaign], checks, out))
        rendered.append(Rendered(spec, spec.filename, checks))
    table_png: str | None = None
    if "competence" in data and data["competence"].runs:
        files.append(_write(lambda: plots.table_7_1_figure(data["competence"], out / TABLE_7_1_PNG)))
        table_png = TABLE_7_1_PNG
    else:
        skipped.append(("Table 7.1", "the 'competence' campaign is not in the database"))
    chapter_9 = acts_figures.draw(db, out, smoke=smoke)  # Figs. 9.7, 9.8 (flexrr.figures.acts)
    files, skipped = files + chapter_9[0], skipped + chapter_9[1]
    orderings = ordering_checks(metrics, backends, sizes=sizes)
    index = out / INDEX
    images = [path.name for path in chapter_9[0]]
    _write(lambda: _write_text(index, index_html(str(db), data, rendered, orderings, table_png, images)))
    files.append(index)
    return Result(tuple(files), tuple(skipped), {c: d.smoke for c, d in data.items()})


def _keys(metrics: dict[str, float], backends: Sequence[str]) -> set[str]:
    """Every metric key a check may read: those computed, and those the thesis' figures and orderings name."""
    keys = set(metrics)
    for spec in FIGURES:
        for key in spec.stated:
            keys.update(expand(key, backends))
    for o in ORDERINGS:
        keys.update(expand(o.greater, backends))
        keys.update(expand(o.lesser, backends))
    return keys


def _draw(spec: FigureSpec, data: CampaignData, checks: Sequence[StatedCheck], out: Path) -> Path:
    draw = DRAWERS[spec.kind]
    return _write(lambda: draw(spec, data, checks, out / spec.filename))


def _write_text(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def _write(make: Callable[[], Path]) -> Path:
    try:
        return make()
    except OSError as exc:
        raise UsageError(f"cannot write {exc.filename or 'the output'}: {exc.strerror}") from None
