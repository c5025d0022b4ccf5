"""Our numbers beside the thesis': each stated value and each claimed ordering, checked against the rows.

A stated value (:class:`~flexrr.figures.thesis.Stated`) is *matched* when
our metric lies in its range; an ordering
(:class:`~flexrr.figures.thesis.Ordering`) is *reversed* when our numbers
point the other way — a disagreement in direction, which the report states
in a sentence. Equal values (both 100 %, say) are not a reversal.

Every check carries the number of cases behind our values (``n``, the
smaller side for an ordering). Below :data:`MIN_CASES` no verdict is given —
neither "in range"/"outside" nor "agrees"/"disagrees": the check says it has
too few cases to judge (a ``--smoke`` run has two per test set).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from enum import Enum

from flexrr.figures.thesis import BUCKET_LABELS, GROUPS, ORDERINGS, FigureSpec, Ordering, Stated, format_value

BACKEND = "{backend}"

#: The fewest cases on which a check gives a verdict (fewer: "too few cases").
MIN_CASES = 5

_GROUP_LABELS = dict(GROUPS)
_CONFIG_LABELS = {
    "flex-rr": "FLEX-RR",
    "flex-r": "FLEX-R",
    "flex-replan": "FLEX-REPLAN",
    "via-replan": "FLEX-RR via REPLAN",
    "kernel": "kernel replanning",
    "scratch": "replanning from scratch",
}


def config_label(config: str) -> str:
    """The thesis' name of a configuration (``flex-rr`` → ``FLEX-RR``); a backend keeps its name."""
    return _CONFIG_LABELS.get(config, config)


def group_label(group: str) -> str:
    """The thesis' name of a §7.2 test set (``rover-hard`` → ``Planetary Rover (Hard)``)."""
    return _GROUP_LABELS.get(group, group)


def expand(key: str, backends: Iterable[str]) -> list[str]:
    """The metric keys a key with ``{backend}`` stands for (the key itself when it has none)."""
    if BACKEND not in key:
        return [key]
    return [key.replace(BACKEND, b) for b in backends]


def unit_of(key: str) -> str:
    """How a metric is shown: ``%`` for shares and rates, ``s`` for CPU times, plain for stability and lengths."""
    kind = key.split("/", 1)[0]
    if kind in ("median-repair-cpu", "kernel-cpu", "kernel-max-cpu"):
        return "s"
    if kind in ("stability", "kernel-length"):
        return ""
    return "%"


def describe(key: str) -> str:
    """A metric key in words, e.g. ``competence/zenotravel/flex-r`` → ``FLEX-R competence, ZenoTravel``."""
    kind, *parts = key.split("/")
    if kind == "competence":
        return f"{config_label(parts[1])} competence, {group_label(parts[0])}"
    if kind == "solved-within":
        return f"{config_label(parts[1])}: share repaired within {format_value(float(parts[2]), 's')}, {group_label(parts[0])}"
    if kind == "unsolved":
        return f"{config_label(parts[1])}: share not repaired, {group_label(parts[0])}"
    if kind == "median-repair-cpu":
        return f"{config_label(parts[1])} median repair CPU, {group_label(parts[0])}"
    if kind == "stability":
        return f"{config_label(parts[1])} mean stability, {group_label(parts[0])}"
    if kind.endswith("-bucket"):
        domain, backend, klass, bucket = parts
        cls = "all cases" if klass == "all" else f"length class {int(klass) + 1}"
        return f"{backend}: share '{BUCKET_LABELS[int(bucket)]}', {cls} ({domain}, {kind.removesuffix('-bucket')})"
    if kind == "kernel-cpu":
        return f"{config_label(parts[1])} mean CPU ({parts[0]})"
    if kind == "kernel-max-cpu":
        return f"{config_label(parts[1])} worst CPU ({parts[0]})"
    if kind == "kernel-faster":
        return f"share of cases where kernel replanning is faster ({parts[0]})"
    if kind == "kernel-length":
        return f"{config_label(parts[1])} mean plan length ({parts[0]})"
    return key


@dataclass(frozen=True, slots=True)
class StatedCheck:
    """A value the thesis states, beside ours (``None`` when our rows do not give it)."""

    key: str
    stated: Stated
    ours: float | None
    n: int | None = None  # the cases behind ours (None: not counted)

    @property
    def few(self) -> bool:
        """Too few cases behind ours for a verdict."""
        return self.n is not None and self.n < MIN_CASES

    @property
    def matched(self) -> bool | None:
        """Whether ours is in the stated range (2 points of slack for an "about"); ``None`` without ours or cases."""
        if self.ours is None or self.few:
            return None
        slack = 0.02 if self.stated.approx else 1e-9
        return self.stated.contains(self.ours, slack)


def stated_checks(
    spec: FigureSpec,
    metrics: Mapping[str, float],
    backends: Sequence[str],
    sizes: Mapping[str, int] | None = None,
) -> list[StatedCheck]:
    """Every stated value of a figure beside our metric for it (one per backend for a ``{backend}`` key)."""
    return [
        StatedCheck(k, stated, metrics.get(k), None if sizes is None else sizes.get(k, 0))
        for key, stated in spec.stated.items()
        for k in expand(key, backends)
    ]


class Verdict(Enum):
    """How our numbers relate to an ordering the thesis claims."""

    AGREES = "agrees"
    EQUAL = "equal"
    REVERSED = "reversed"
    MISSING = "missing"
    FEW = "few"  # fewer than MIN_CASES cases: no verdict


@dataclass(frozen=True, slots=True)
class OrderingCheck:
    """An ordering the thesis claims, with our two values and the verdict."""

    ordering: Ordering
    greater_key: str
    lesser_key: str
    greater: float | None
    lesser: float | None
    n: int | None = None  # the cases behind the smaller side (None: not counted)

    @property
    def verdict(self) -> Verdict:
        """Agrees, equal, reversed (a disagreement in direction), missing (a value is not in our rows), or few."""
        if self.greater is None or self.lesser is None:
            return Verdict.MISSING
        if self.n is not None and self.n < MIN_CASES:
            return Verdict.FEW
        if self.greater == self.lesser or (math.isinf(self.greater) and math.isinf(self.lesser)):
            return Verdict.EQUAL
        if math.isclose(self.greater, self.lesser, rel_tol=1e-9, abs_tol=1e-12):
            return Verdict.EQUAL
        return Verdict.AGREES if self.greater > self.lesser else Verdict.REVERSED

    def sentence(self) -> str:
        """The check in one sentence, with both values."""
        unit = unit_of(self.greater_key)
        g = "–" if self.greater is None else format_value(self.greater, unit)
        lesser = "–" if self.lesser is None else format_value(self.lesser, unit)
        cases = "" if self.n is None else f", n = {self.n}"
        ours = f"ours: {describe(self.greater_key)} {g} vs {describe(self.lesser_key)} {lesser}{cases}"
        verdict = self.verdict
        if verdict is Verdict.FEW:
            return (
                f"Too few cases to judge (n = {self.n}, fewer than {MIN_CASES}): the thesis "
                f"({self.ordering.where}) claims {self.ordering.claim}; {ours}."
            )
        if verdict is Verdict.REVERSED:
            return f"Disagrees in direction with the thesis ({self.ordering.where}): it claims {self.ordering.claim}; {ours}."
        if verdict is Verdict.EQUAL:
            return f"No difference where the thesis ({self.ordering.where}) claims {self.ordering.claim}; {ours}."
        if verdict is Verdict.MISSING:
            return f"Not measured: {self.ordering.claim} ({self.ordering.where})."
        return f"Agrees with the thesis ({self.ordering.where}): {self.ordering.claim}; {ours}."


def ordering_checks(
    metrics: Mapping[str, float],
    backends: Sequence[str],
    orderings: Iterable[Ordering] = ORDERINGS,
    sizes: Mapping[str, int] | None = None,
) -> list[OrderingCheck]:
    """Every ordering the thesis claims, checked against our metrics (one check per backend where it applies).

    ``sizes``: the cases behind each metric; the smaller of an ordering's
    two sides is its ``n``.
    """
    out: list[OrderingCheck] = []
    for o in orderings:
        for g, lesser in zip(expand(o.greater, backends), expand(o.lesser, backends), strict=True):
            n = None if sizes is None else min(sizes.get(g, 0), sizes.get(lesser, 0))
            out.append(OrderingCheck(o, g, lesser, metrics.get(g), metrics.get(lesser), n))
    return out
