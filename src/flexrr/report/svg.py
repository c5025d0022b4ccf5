"""Small inline SVG line charts for the run report: no scripts, no fonts or files to fetch.

A :class:`Chart` has polylines (:class:`Line`), horizontal rules (bounds),
vertical markers (impasses, switches) and shaded bands (the reserve); each
element carries ``data-*`` attributes with the values it draws, so a test
(or a reader's script) can check the picture against the log.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from flexrr.report.numbers import number

WIDTH, HEIGHT = 720, 250
LEFT, RIGHT, TOP, BOTTOM = 64, 16, 26, 40

#: Colours (colour-blind safe, Okabe-Ito).
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000")


@dataclass(frozen=True, slots=True)
class Line:
    """A polyline through ``points`` (x, y); ``None`` y values break it."""

    label: str
    points: tuple[tuple[float, float | None], ...]
    colour: str
    dash: str = ""
    markers: bool = False
    css: str = "series"


@dataclass(frozen=True, slots=True)
class Rule:
    """A horizontal line at ``y`` (a bound), drawn from ``x0`` to ``x1`` (the whole axis when ``None``)."""

    label: str
    y: float
    colour: str = "#B00020"
    x0: float | None = None
    x1: float | None = None
    css: str = "bound"


@dataclass(frozen=True, slots=True)
class Marker:
    """A vertical line at ``x`` with a short tag above the plot (an impasse, a switch)."""

    x: float
    tag: str
    title: str
    colour: str = "#444"
    css: str = "impasse"


@dataclass(frozen=True, slots=True)
class Band:
    """A shaded area between ``lower`` and ``upper`` at each x (a reserve)."""

    label: str
    points: tuple[tuple[float, float, float], ...]
    colour: str = "#B00020"


@dataclass(frozen=True, slots=True)
class Chart:
    title: str
    x_label: str
    y_label: str
    lines: tuple[Line, ...] = ()
    rules: tuple[Rule, ...] = ()
    markers: tuple[Marker, ...] = ()
    bands: tuple[Band, ...] = ()
    x_range: tuple[float, float] | None = None
    integer_x: bool = False
    attributes: dict[str, str] = field(default_factory=dict)


def _a(text: object) -> str:
    return html.escape(str(text), quote=True)


def nice_ticks(lo: float, hi: float, count: int = 5) -> list[float]:
    """About ``count`` round tick values covering [lo, hi]."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo]
    raw = (hi - lo) / count
    power = 10 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 2.5, 5, 10) if m * power >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    ticks, t = [], first
    while t <= hi + step * 1e-9:
        ticks.append(round(t, 12))
        t += step
    return ticks


def _extent(chart: Chart) -> tuple[float, float, float, float]:
    xs: list[float] = []
    ys: list[float] = []
    for line in chart.lines:
        for x, y in line.points:
            xs.append(x)
            if y is not None:
                ys.append(y)
    ys.extend(r.y for r in chart.rules)
    for band in chart.bands:
        for x, lo, hi in band.points:
            xs.append(x)
            ys.extend((lo, hi))
    xs.extend(m.x for m in chart.markers)
    x0, x1 = chart.x_range or ((min(xs), max(xs)) if xs else (0.0, 1.0))
    if x1 <= x0:
        x1 = x0 + 1
    y0, y1 = (min(ys), max(ys)) if ys else (0.0, 1.0)
    pad = (y1 - y0) * 0.08 or max(abs(y0) * 0.1, 1.0)
    return x0, x1, y0 - pad, y1 + pad


class _Scale:
    def __init__(self, x0: float, x1: float, y0: float, y1: float) -> None:
        self.x0, self.x1, self.y0, self.y1 = x0, x1, y0, y1

    def x(self, v: float) -> float:
        return LEFT + (v - self.x0) / (self.x1 - self.x0) * (WIDTH - LEFT - RIGHT)

    def y(self, v: float) -> float:
        return HEIGHT - BOTTOM - (v - self.y0) / (self.y1 - self.y0) * (HEIGHT - TOP - BOTTOM)


def _axes(chart: Chart, s: _Scale) -> list[str]:
    out = [
        f"<rect x='{LEFT}' y='{TOP}' width='{WIDTH - LEFT - RIGHT}' height='{HEIGHT - TOP - BOTTOM}' "
        "fill='white' stroke='#999'/>"
    ]
    for t in nice_ticks(s.y0, s.y1):
        y = s.y(t)
        out.append(f"<line x1='{LEFT}' x2='{WIDTH - RIGHT}' y1='{y:.1f}' y2='{y:.1f}' stroke='#eee'/>")
        out.append(f"<text x='{LEFT - 4}' y='{y + 4:.1f}' text-anchor='end' class='tick'>{number(t)}</text>")
    xticks = nice_ticks(s.x0, s.x1, 8)
    if chart.integer_x:
        xticks = [t for t in xticks if float(t).is_integer()]
    for t in xticks:
        x = s.x(t)
        out.append(
            f"<text x='{x:.1f}' y='{HEIGHT - BOTTOM + 14}' text-anchor='middle' class='tick'>{number(t)}</text>"
        )
    out.append(
        f"<text x='{(LEFT + WIDTH - RIGHT) / 2}' y='{HEIGHT - 6}' text-anchor='middle' class='axis'>"
        f"{_a(chart.x_label)}</text>"
    )
    out.append(
        f"<text transform='translate(14 {(TOP + HEIGHT - BOTTOM) / 2}) rotate(-90)' text-anchor='middle' "
        f"class='axis'>{_a(chart.y_label)}</text>"
    )
    return out


def _line(line: Line, s: _Scale) -> str:
    runs: list[list[str]] = [[]]
    dots = []
    for x, y in line.points:
        if y is None:
            runs.append([])
            continue
        px, py = s.x(x), s.y(y)
        runs[-1].append(f"{px:.1f},{py:.1f}")
        if line.markers:
            dots.append(
                f"<circle cx='{px:.1f}' cy='{py:.1f}' r='3' fill='{line.colour}' data-x='{x!r}' data-y='{y!r}'>"
                f"<title>{_a(line.label)}: {number(y)} at {number(x)}</title></circle>"
            )
    dash = f" stroke-dasharray='{line.dash}'" if line.dash else ""
    paths = "".join(
        f"<polyline points='{' '.join(r)}' fill='none' stroke='{line.colour}' stroke-width='2'{dash}/>"
        for r in runs
        if r
    )
    return f"<g class='{line.css}' data-label='{_a(line.label)}'>{paths}{''.join(dots)}</g>"


def _rule(rule: Rule, s: _Scale) -> str:
    x0 = s.x(rule.x0 if rule.x0 is not None else s.x0)
    x1 = s.x(rule.x1 if rule.x1 is not None else s.x1)
    y = s.y(rule.y)
    return (
        f"<line class='{rule.css}' x1='{x0:.1f}' x2='{x1:.1f}' y1='{y:.1f}' y2='{y:.1f}' stroke='{rule.colour}' "
        f"stroke-width='2' stroke-dasharray='6 3' data-label='{_a(rule.label)}' data-y='{rule.y!r}'>"
        f"<title>{_a(rule.label)}</title></line>"
    )


def _marker(m: Marker, s: _Scale) -> str:
    x = s.x(m.x)
    return (
        f"<g class='{m.css}' data-x='{m.x!r}'><title>{_a(m.title)}</title>"
        f"<line x1='{x:.1f}' x2='{x:.1f}' y1='{TOP}' y2='{HEIGHT - BOTTOM}' stroke='{m.colour}' "
        "stroke-width='1.5' stroke-dasharray='2 2'/>"
        f"<text x='{x:.1f}' y='{TOP - 6}' text-anchor='middle' class='tag' fill='{m.colour}'>{_a(m.tag)}</text></g>"
    )


def _band(band: Band, s: _Scale) -> str:
    upper = [f"{s.x(x):.1f},{s.y(hi):.1f}" for x, _, hi in band.points]
    lower = [f"{s.x(x):.1f},{s.y(lo):.1f}" for x, lo, _ in reversed(band.points)]
    return (
        f"<polygon class='reserve' points='{' '.join(upper + lower)}' fill='{band.colour}' fill-opacity='0.15' "
        f"stroke='none' data-label='{_a(band.label)}'><title>{_a(band.label)}</title></polygon>"
    )


def legend(chart: Chart) -> str:
    """The chart's legend as HTML (it wraps and prints better than SVG text)."""
    items = []
    for line in chart.lines:
        style = ("dotted" if line.dash.startswith("2 ") else "dashed") if line.dash else "solid"
        items.append(
            f"<span class='key'><i style='border-top:2px {style} {line.colour}'></i>{_a(line.label)}</span>"
        )
    for rule in chart.rules:
        if rule.css == "bound":
            items.append(
                f"<span class='key'><i style='border-top:2px dashed {rule.colour}'></i>{_a(rule.label)}</span>"
            )
    ticks = [r for r in chart.rules if r.css == "precondition"]
    if ticks:
        items.append(
            f"<span class='key'><i style='border-top:2px dashed {ticks[0].colour}'></i>"
            "a step's numeric precondition (at that step)</span>"
        )
    for band in chart.bands:
        items.append(
            f"<span class='key'><i class='band' style='background:{band.colour}'></i>{_a(band.label)}</span>"
        )
    return "<div class='legend'>" + "".join(items) + "</div>"


def render(chart: Chart, css: Sequence[str] = ("plot",)) -> str:
    """The chart as an ``<svg>`` element (with ``role='img'`` and its title)."""
    s = _Scale(*_extent(chart))
    attrs = "".join(f" data-{k}='{_a(v)}'" for k, v in chart.attributes.items())
    body = [
        *(_band(b, s) for b in chart.bands),
        *_axes(chart, s),
        *(_rule(r, s) for r in chart.rules),
        *(_line(line, s) for line in chart.lines),
        *(_marker(m, s) for m in chart.markers),
    ]
    # the axes' white rectangle goes under the bands: draw it first
    body.insert(0, body.pop(len(chart.bands)))
    return (
        f"<svg class='{' '.join(css)}' role='img' aria-label='{_a(chart.title)}' viewBox='0 0 {WIDTH} {HEIGHT}' "
        f"width='{WIDTH}' height='{HEIGHT}' xmlns='http://www.w3.org/2000/svg'{attrs}>"
        f"<title>{_a(chart.title)}</title>" + "".join(body) + "</svg>"
    )
