"""What the thesis reports for Ch. 7 and §8.5, transcribed from its text, each value with its source.

Only numbers the text states are here. Most of the thesis' figures are
plots whose bars the text does not quote; for those this module keeps the
sentences the text says about them (:attr:`FigureSpec.notes`) and the
orderings it claims (:data:`ORDERINGS`), which :mod:`flexrr.figures.compare`
checks against our rows. Nothing is read off a plot.

A stated value is a range ``[low, high]``: an exact number has
``low == high``; "most of the cases" is ``[0.5, 1]``; "about 25 %" is
``[0.25, 0.25]`` with ``approx=True``. Rates and shares are fractions.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from flexrr.experiment.campaign import BUCKETS as CAMPAIGN_BUCKETS

#: Where every value of this module comes from.
THESIS = "E. Scala, PhD thesis (Univ. of Turin, 2013), Ch. 7 and §8.5"


@dataclass(frozen=True, slots=True)
class Stated:
    """A value the thesis' text states, as the range ``[low, high]`` it allows, with its source."""

    low: float
    high: float
    source: str
    quote: str
    approx: bool = False
    unit: str = "%"

    def __post_init__(self) -> None:
        if self.low > self.high:
            raise ValueError(f"stated range [{self.low}, {self.high}] is empty ({self.source})")

    @property
    def exact(self) -> bool:
        """True when the text gives one number (not a bound such as "most")."""
        return self.low == self.high

    def label(self) -> str:
        """The value as the text gives it: ``99 %``, ``≈ 75 %``, ``≥ 50 %``, ``≤ 1 s``, ``0.907``."""
        if self.exact:
            return ("≈ " if self.approx else "") + format_value(self.low, self.unit)
        if self.unit == "%" and self.high >= 1.0:
            return "≥ " + format_value(self.low, self.unit)
        if self.low <= 0.0:
            return "≤ " + format_value(self.high, self.unit)
        if self.unit == "%":
            return f"{100 * self.low:.3g}–{100 * self.high:.3g} %"
        return f"{format_value(self.low, self.unit)}–{format_value(self.high, self.unit)}"

    def contains(self, value: float, slack: float = 0.0) -> bool:
        """Whether ``value`` lies in the stated range, widened by ``slack`` on each side."""
        return self.low - slack <= value <= self.high + slack


def format_value(value: float, unit: str) -> str:
    """A metric's value for a reader: fractions as percentages, seconds with ``s``, plain numbers to 3 digits."""
    if unit == "%":
        return f"{100 * value:.3g} %"
    if unit == "s":
        return f"{value:.3g} s"
    return f"{value:.3g}"


# ---------------------------------------------------------------- §7.2: groups, configurations, budgets

#: The §7.2 test sets, in the order of Table 7.1's columns: (group key, label).
GROUPS: tuple[tuple[str, str], ...] = (
    ("rover-medium", "Planetary Rover (Medium)"),
    ("rover-hard", "Planetary Rover (Hard)"),
    ("driverlog", "DriverLog"),
    ("zenotravel", "ZenoTravel"),
)

#: The three configurations of §7.1 as the ``runs.config`` column names them, with the thesis' labels.
CONFIGS: tuple[tuple[str, str], ...] = (
    ("flex-rr", "FLEX-RR"),
    ("flex-r", "FLEX-R (ReCon alone)"),
    ("flex-replan", "FLEX-REPLAN"),
)

#: §7.2.1: "we allotted 200s to both FLEX-REPLAN and FLEX-RR ... FLEX-RR gives just 30s to ReCon and 170s to
#: the Replan" (FLEX-R is FLEX-RR with the Replan switched off, so ReCon's 30 s).
COMPETENCE_BUDGETS_S: Mapping[str, str] = {
    "flex-rr": "ReCon 30 s + Replan 170 s",
    "flex-r": "ReCon 30 s",
    "flex-replan": "Replan 200 s",
}

#: §7.2.1 (Fig. 7.3): "we partitioned the allotted 200s of CPU time into 7 sub-intervals". The text does not
#: give the interval edges; these are ours, chosen to resolve the thresholds the text names (50 ms, 1 s, 200 s).
CPU_INTERVALS_S: tuple[float, ...] = (0.05, 0.1, 1.0, 5.0, 30.0, 100.0, 200.0)
CPU_INTERVALS_NOTE = (
    "The thesis splits the 200 s budget into 7 CPU-time intervals without stating their edges (§7.2.1); "
    "the edges used here (50 ms, 100 ms, 1 s, 5 s, 30 s, 100 s, 200 s) are flexrr's choice, made to resolve "
    "the thresholds its text names (50 ms, 1 s, 200 s)."
)


# ---------------------------------------------------------------- Table 7.1 (§7.2.2)

#: Table 7.1 rows as ``(row key, label)``; the row keys are what :mod:`flexrr.figures.summary` computes.
TABLE_7_1_ROWS: tuple[tuple[str, str], ...] = (
    ("flex-rr", "FLEX-RR"),
    ("flex-replan", "REPLAN"),
    ("via-replan", "FLEX-RR VIA REPLAN"),
)

_T71 = "Table 7.1 (§7.2.2)"
_T71_QUOTE = "Table 7.1: The Stability measured for each domain"

#: Table 7.1, "The Stability measured for each domain": (row, group) -> stated stability. The thesis leaves
#: FLEX-RR VIA REPLAN on Planetary Rover (Medium) as "##" (no case was solved via REPLAN), so it is absent.
TABLE_7_1: Mapping[tuple[str, str], Stated] = {
    ("flex-rr", "rover-medium"): Stated(0.907, 0.907, _T71, _T71_QUOTE, unit=""),
    ("flex-rr", "rover-hard"): Stated(0.807, 0.807, _T71, _T71_QUOTE, unit=""),
    ("flex-rr", "driverlog"): Stated(0.971, 0.971, _T71, _T71_QUOTE, unit=""),
    ("flex-rr", "zenotravel"): Stated(0.97, 0.97, _T71, _T71_QUOTE, unit=""),
    ("flex-replan", "rover-medium"): Stated(0.709, 0.709, _T71, _T71_QUOTE, unit=""),
    ("flex-replan", "rover-hard"): Stated(0.646, 0.646, _T71, _T71_QUOTE, unit=""),
    ("flex-replan", "driverlog"): Stated(0.791, 0.791, _T71, _T71_QUOTE, unit=""),
    ("flex-replan", "zenotravel"): Stated(0.50, 0.50, _T71, _T71_QUOTE, unit=""),
    ("via-replan", "rover-hard"): Stated(0.40, 0.40, _T71, _T71_QUOTE, unit=""),
    ("via-replan", "driverlog"): Stated(0.85, 0.85, _T71, _T71_QUOTE, unit=""),
    ("via-replan", "zenotravel"): Stated(0.62, 0.62, _T71, _T71_QUOTE, unit=""),
}

#: §7.2.2: the stability costs the thesis used (Lowrance–Wagner operations).
STABILITY_COSTS = "insert/delete α = 5, change of modality γ = 1, swap θ = 6 (§7.2.2)"


# ---------------------------------------------------------------- §7.3 / §7.4 buckets and classes

#: The ranges §7.3 names its intervals by, one per bucket of :data:`flexrr.experiment.campaign.BUCKETS`.
_RANGES = ("0-100 ms", "101-1000 ms", "1-5 s", "5-15 s", "15-60 s")
#: §7.3's six performance intervals: (label, upper bound in seconds); "failure" is beyond the 60 s limit.
#: The campaigns' buckets (one definition), labelled with the thesis' ranges.
BUCKETS: tuple[tuple[str, float], ...] = tuple(
    (f"{name} ({span})", limit) for (name, limit), span in zip(CAMPAIGN_BUCKETS, _RANGES, strict=True)
)
FAILURE = "failure (no answer in the limit)"
BUCKET_LABELS: tuple[str, ...] = (*(label for label, _ in BUCKETS), FAILURE)

#: §7.3: "5 classes of problems (0-10,11-20,...,41-50) for the Planetary Rover and 5 classes ... (0-15,...,61-75)
#: for the DriverLog": DMAP-length classes as inclusive (low, high).
LENGTH_CLASSES: Mapping[str, tuple[tuple[int, int], ...]] = {
    "rover": ((0, 10), (11, 20), (21, 30), (31, 40), (41, 50)),
    "driverlog": ((0, 15), (16, 30), (31, 45), (46, 60), (61, 75)),
}

#: §7.3 and §7.4: "we imposed a cpu-time limit of 60 seconds".
SCALING_BUDGET = "ReCon 60 s per case (§7.3, §7.4)"

#: §7.4: the optimisation criteria.
OBJECTIVES: Mapping[str, str] = {
    "rover": "minimise the communication cost (§7.4)",
    "driverlog": "minimise the total fuel used (§7.4)",
}

#: §7.3: the thesis' case counts and CSP sizes (Choco), for the explanations.
SCALING_SUITES: Mapping[str, str] = {
    "rover": "405 cases, plans of 1-50 actions; CSPs of 1500 variables and 1783 constraints on average (§7.3)",
    "driverlog": "225 cases, plans of 1-75 actions; CSPs of 838 variables and 923 constraints on average (§7.3)",
}


# ---------------------------------------------------------------- figures


@dataclass(frozen=True, slots=True)
class FigureSpec:
    """One figure of the thesis: what it shows, which campaign reproduces it, and what the text says about it.

    ``stated`` maps a metric key of :func:`flexrr.figures.summary.metrics`
    (e.g. ``competence/zenotravel/flex-r``) to the value the text states
    for it; a key may contain ``{backend}``, which stands for every ReCon
    backend of the campaign. ``notes`` are the text's other statements about
    the figure, quoted, with their source.
    """

    number: str
    caption: str
    campaign: str
    kind: str
    domain: str
    section: str
    groups: tuple[str, ...] = ()
    variant: str = ""
    stated: Mapping[str, Stated] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    @property
    def filename(self) -> str:
        """The PNG's file name, e.g. ``fig7-2.png``."""
        return "fig" + self.number.replace(".", "-") + ".png"


def _most(source: str, quote: str) -> Stated:
    """ "most of the cases": more than half."""
    return Stated(0.5, 1.0, source, quote)


def _s(value: float, source: str, quote: str, approx: bool = False) -> Stated:
    return Stated(value, value, source, quote, approx)


def _range(low: float, high: float, source: str, quote: str) -> Stated:
    return Stated(low, high, source, quote)


_VF = 0  # index of the "very fast" bucket
_FAIL = len(BUCKETS)  # index of the "failure" bucket
_ROVER_OVER_20 = "the categories with more than 20 actions fails some time (10% to 30 %). However, also for this classes, there are a non negligible set of cases that were solved in less than 100 ms. (60-75%)"


def _rover_scaling_stated() -> dict[str, Stated]:
    src = "§7.3, Fig. 7.8"
    stated = {
        f"scaling-bucket/rover/{{backend}}/0/{_VF}": _s(
            1.0,
            src,
            "for plans whose length is less or equal to 10 actions ... the mechanism provided an answer in less "
            "than 100 ms for all the submitted cases",
        ),
    }
    for k in (2, 3, 4):
        stated[f"scaling-bucket/rover/{{backend}}/{k}/{_VF}"] = _range(0.60, 0.75, src, _ROVER_OVER_20)
        stated[f"scaling-bucket/rover/{{backend}}/{k}/{_FAIL}"] = _range(0.10, 0.30, src, _ROVER_OVER_20)
    stated[f"scaling-bucket/rover/{{backend}}/4/{_FAIL}"] = _s(
        0.30,
        src,
        'the percentage of failing situation for the class "41-50" actions is estimated almost in the 30 %',
        approx=True,
    )
    return stated


#: §8.5.1's two statements about the kernel's CPU time, for both ZenoTravel versions (Figs. 8.1-8.2).
_KERNEL_UNDER_1S = Stated(
    0.0,
    1.0,
    "§8.5.1, Figs. 8.1-8.2",
    "in all test cases the amount of the time spent for re-establishing the condition is always under 1 sec.",
    unit="s",
)
_KERNEL_FASTER = _s(
    1.0,
    "§8.5.1, Figs. 8.1-8.2",
    "the repair mechanism outperforms the replanning from scratch in all cases we tested",
)

FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "7.2",
        "ZenoTravel Domain: Competence",
        "competence",
        "competence",
        "zenotravel",
        "§7.2.1",
        groups=("zenotravel",),
        stated={
            "competence/zenotravel/flex-rr": _s(
                1.0,
                "§7.2.1, Fig. 7.2",
                "FLEX-RR takes advantage of both ReCon and Replan and always finds a solution",
            ),
            "competence/zenotravel/flex-r": _s(
                0.99, "§7.2.1, Fig. 7.2", "Recon alone was able to repair 99% of the cases"
            ),
            "competence/zenotravel/flex-replan": _s(
                0.75,
                "§7.2.1, Fig. 7.2",
                "in about 25% of the cases, FLEX-REPLAN was unable to find a solution within the threshold of 200 "
                "seconds of CPU time",
                approx=True,
            ),
        },
        notes=(
            "81 cases, 4-13 passengers, 4-10 cities, plans of 18-44 steps (§7.2.1).",
            "The text around Fig. 7.3 says instead that 20% of the cases were not solved by FLEX-REPLAN within "
            "200 s; the 25% of the Fig. 7.2 text is the one shown here.",
        ),
    ),
    FigureSpec(
        "7.3",
        "ZenoTravel Domain: Computational Cost",
        "competence",
        "cpu",
        "zenotravel",
        "§7.2.1",
        groups=("zenotravel",),
        stated={
            "solved-within/zenotravel/flex-rr/0.05": _most(
                "§7.2.1, Fig. 7.3", "FLEX-RR solved most of the cases in less than 50 msec"
            ),
            "unsolved/zenotravel/flex-replan": _s(
                0.20, "§7.2.1, Fig. 7.3", "a significant number of cases (20%) was not solved within 200s"
            ),
        },
        notes=(
            '"the majority of cases solved by FLEX-REPLAN required less than 1 second of cpu-time" (§7.2.1).',
            CPU_INTERVALS_NOTE,
        ),
    ),
    FigureSpec(
        "7.4",
        "DriverLog Domain: Competence",
        "competence",
        "competence",
        "driverlog",
        "§7.2.1",
        groups=("driverlog",),
        notes=(
            "Thesis: shape only, values not stated in text. 60 cases, plans of 17-64 actions (§7.2.1).",
            '"FLEX-REPLAN behaves quite inefficiently in this domain, while FLEX-RR performs quite well"; "a not '
            'negligible set of cases has been solved by FLEX-RR via REPLAN", each after ReCon proved that the DMAP '
            "had no solution, never after a ReCon timeout (§7.2.1).",
        ),
    ),
    FigureSpec(
        "7.5",
        "DriverLog Domain: Cpu Time",
        "competence",
        "cpu",
        "driverlog",
        "§7.2.1",
        groups=("driverlog",),
        stated={
            "solved-within/driverlog/flex-rr/1.0": _most(
                "§7.2.1, Fig. 7.5", "FLEX-RR solved most of the problems in less than 1s of CPU time"
            ),
        },
        notes=(
            '"FLEX-REPLAN solved just few of cases in such a time [1 s]" and "there is a significant number of '
            'cases that FLEX-REPLAN was not able to solve given the time threshold" (§7.2.1); no numbers stated.',
            CPU_INTERVALS_NOTE,
        ),
    ),
    FigureSpec(
        "7.6",
        "Planetary Rover Domain: Competence",
        "competence",
        "competence",
        "rover",
        "§7.2.1",
        groups=("rover-medium", "rover-hard"),
        stated={
            "competence/rover-medium/flex-r": _s(
                0.914,
                "§7.2.1, Fig. 7.6",
                "The ability of ReCon alone to find a new plan decreases from medium to hard case (from 0,914 to 0,806)",
            ),
            "competence/rover-hard/flex-r": _s(
                0.806,
                "§7.2.1, Fig. 7.6",
                "The ability of ReCon alone to find a new plan decreases from medium to hard case (from 0,914 to 0,806)",
            ),
        },
        notes=(
            "45 medium cases (time and power constrained) and 36 hard ones (also communication cost and "
            "information loss), plans of 15-20 actions (§7.2.1).",
            '"FLEX-RR has high competence in both"; the FLEX-RR and FLEX-REPLAN values are not stated in the text.',
            "When FLEX-RR invoked the Replan on hard cases, in 50% of them ReCon had proved that the DMAP had no "
            "solution; in the rest ReCon had timed out (§7.2.1).",
        ),
    ),
    FigureSpec(
        "7.7",
        "Planetary Rover Domain: Cpu-Time",
        "competence",
        "cpu",
        "rover",
        "§7.2.1",
        groups=("rover-medium", "rover-hard"),
        stated={
            "solved-within/rover-medium/flex-rr/1.0": _most(
                "§7.2.1, Fig. 7.7",
                "FLEX-RR is not only able to find a solution in less than one second for most of the medium cases",
            ),
        },
        notes=(
            '"... but also for many of the hard cases" (§7.2.1); not a number.',
            CPU_INTERVALS_NOTE,
        ),
    ),
    FigureSpec(
        "7.8",
        "Scaling Up Tests for the Planetary Rover Domain",
        "scaling",
        "buckets",
        "rover",
        "§7.3",
        stated=_rover_scaling_stated(),
        notes=(
            "FLEX-R (ReCon alone), 405 cases, plans of 1-50 actions, 60 s limit; a success is any answer (a "
            "reconfiguration or a proof that none exists) within the limit (§7.3).",
            '"until 20 actions FLEX-R is very efficient. As a matter of fact, only few cases exceeds 1 seconds" (§7.3).',
        ),
    ),
    FigureSpec(
        "7.9",
        "Scaling Up Tests for the DriverLog Domain",
        "scaling",
        "buckets",
        "driverlog",
        "§7.3",
        stated={
            f"scaling-bucket/driverlog/{{backend}}/0/{_VF}": _s(
                1.0,
                "§7.3, Fig. 7.9",
                "the first class of difficulty (from 0 to 15 actions) ... we solve the DMAP in less than 100ms in the "
                "100% of cases",
            ),
        },
        notes=(
            "FLEX-R, 225 cases, plans of 1-75 actions, 60 s limit (§7.3).",
            '"only two plans with actions included between 61 and 75 have not been solved within the time '
            'threshold" (a count, not a share; §7.3).',
            '"the DMAP behavior for the DriverLog seems smoother than the behavior of the DMAP for the Planetary '
            'Rover" (§7.3).',
        ),
    ),
    FigureSpec(
        "7.10",
        "Scaling Up Tests for the Planetary Rover Domain. Optimizing communication cost",
        "optimise",
        "buckets",
        "rover",
        "§7.4",
        notes=(
            "Thesis: shape only, values not stated in text. A success is a proof of optimality within 60 s (§7.4).",
            "\"the class of problems solved efficiently shrinks to the class of plans whose is '0-10' actions. "
            "Differently, already for the class of '11-20' actions the mechanism requires some extra time\"; \"the "
            'percentage of success is still quite high in all the cases tested" (§7.4).',
        ),
    ),
    FigureSpec(
        "7.11",
        "Scaling Up Tests for the DriverLog Domain. Optimizing fuel consumption",
        "optimise",
        "buckets",
        "driverlog",
        "§7.4",
        stated={
            f"optimise-bucket/driverlog/{{backend}}/0/{_VF}": _s(
                1.0,
                "§7.4, Fig. 7.11",
                "for the first class of difficulty the solver was able to find the optimal solution in less than 100 "
                "ms in all the cases",
            ),
        },
        notes=(
            "A success is a proof of optimality within 60 s (§7.4).",
            '"The performance of the approach degrades only when the number of the actions to consider is greater '
            "than 60. However, till the 45 actions just the 2% of cases required 15 seconds of cpu-time while the "
            'most of cases have been solved with a maximum of 5 seconds" (§7.4).',
        ),
    ),
    FigureSpec(
        "8.1",
        "ZenoTravel Domain :: Normal Version :: Cpu-time",
        "kernel-replanning",
        "kernel-cpu",
        "zenotravel",
        "§8.5.1",
        variant="normal",
        stated={
            "kernel-faster/normal": _KERNEL_FASTER,
            "kernel-max-cpu/normal/kernel": _KERNEL_UNDER_1S,
        },
        notes=(
            "Per-case values only in the plot. 7 hardest IPC-2002 ZenoTravel problems × 5 noise amounts = 35 cases "
            "per domain (§8.5).",
            '"the repair mechanism outperforms the replanning from scratch in all cases we tested" (§8.5.1).',
        ),
    ),
    FigureSpec(
        "8.2",
        "ZenoTravel Domain :: Hard Version :: Cpu-time",
        "kernel-replanning",
        "kernel-cpu",
        "zenotravel",
        "§8.5.1",
        variant="hard",
        stated={
            "kernel-faster/hard": _KERNEL_FASTER,
            "kernel-max-cpu/hard/kernel": _KERNEL_UNDER_1S,
        },
        notes=(
            "Hard version: refuel only in cities with a refuel station (§8.5). Per-case values only in the plot.",
            '"In this latter cases the replanning performs rather bad since the performance degrades rapidly. For '
            'instance in case number 6, the replanning from scratch found a solution only after 25 secs." (§8.5.1).',
        ),
    ),
    FigureSpec(
        "8.3",
        "ZenoTravel Domain :: Normal Version :: Length of the Plan",
        "kernel-replanning",
        "kernel-length",
        "zenotravel",
        "§8.5.2",
        variant="normal",
        notes=(
            "Average over the 5 noise amounts of each case; for kernel replanning the plan is the patch followed by "
            "the old plan (§8.5.2). Thesis: values only in the plot.",
            '"the average length of the plan measured turns out very similar for both architectures" (§8.5.2).',
        ),
    ),
    FigureSpec(
        "8.4",
        "ZenoTravel Domain :: Hard Version :: Length of the Plan",
        "kernel-replanning",
        "kernel-length",
        "zenotravel",
        "§8.5.2",
        variant="hard",
        notes=(
            "Thesis: values only in the plot.",
            '"In the hard domain we have noted that repair performed even better than replanning from scratch" '
            "(§8.5.2).",
        ),
    ),
)


# ---------------------------------------------------------------- orderings the text claims


@dataclass(frozen=True, slots=True)
class Ordering:
    """A direction the thesis claims: metric ``greater`` exceeds metric ``lesser``.

    Metric keys are those of :func:`flexrr.figures.summary.metrics`, e.g.
    ``competence/zenotravel/flex-rr``; ``{backend}`` stands for each ReCon
    backend the campaigns share. ``where`` names the figure or table.
    """

    where: str
    claim: str
    greater: str
    lesser: str
    source: str


def _competence_orderings() -> list[Ordering]:
    out: list[Ordering] = []
    for fig, groups in (
        ("7.2", ("zenotravel",)),
        ("7.4", ("driverlog",)),
        ("7.6", ("rover-medium", "rover-hard")),
    ):
        for g in groups:
            out.append(
                Ordering(
                    f"Fig. {fig}",
                    f"FLEX-RR is more competent than FLEX-REPLAN ({g})",
                    f"competence/{g}/flex-rr",
                    f"competence/{g}/flex-replan",
                    '§7.2.1, §7.5: "FLEX-RR turns out to be more competent too"',
                )
            )
    out.append(
        Ordering(
            "Fig. 7.4",
            "FLEX-RR solves more DriverLog cases than ReCon alone (FLEX-R)",
            "competence/driverlog/flex-rr",
            "competence/driverlog/flex-r",
            '§7.2.1: "a not negligible set of cases has been solved by FLEX-RR via REPLAN"',
        )
    )
    out.append(
        Ordering(
            "Fig. 7.6",
            "ReCon alone (FLEX-R) is more competent on Rover medium than on Rover hard",
            "competence/rover-medium/flex-r",
            "competence/rover-hard/flex-r",
            '§7.2.1: "decreases from medium to hard case (from 0,914 to 0,806)"',
        )
    )
    return out


def _cpu_orderings() -> list[Ordering]:
    return [
        Ordering(
            f"Fig. {fig}",
            f"FLEX-RR's median repair CPU time is lower than FLEX-REPLAN's ({g})",
            f"median-repair-cpu/{g}/flex-replan",
            f"median-repair-cpu/{g}/flex-rr",
            '§7.5: "FLEX-RR outperformed FLEX-REPLAN in all benchmarks"',
        )
        for fig, groups in (
            ("7.3", ("zenotravel",)),
            ("7.5", ("driverlog",)),
            ("7.7", ("rover-medium", "rover-hard")),
        )
        for g in groups
    ]


def _stability_orderings() -> list[Ordering]:
    out = [
        Ordering(
            "Table 7.1",
            f"FLEX-RR keeps plans more stable than FLEX-REPLAN ({g})",
            f"stability/{g}/flex-rr",
            f"stability/{g}/flex-replan",
            '§7.2.2: "FLEX-RR exhibits a higher stability grade than FLEX-REPLAN"',
        )
        for g, _ in GROUPS
    ]
    out.append(
        Ordering(
            "Table 7.1",
            "FLEX-RR's stability is lower on Rover hard than on Rover medium",
            "stability/rover-medium/flex-rr",
            "stability/rover-hard/flex-rr",
            '§7.2.2: "in this domain the stability grade decreases also for FLEX-RR"',
        )
    )
    out.extend(
        Ordering(
            "Table 7.1",
            f"cases FLEX-RR solved via REPLAN are less stable than FLEX-RR's average ({g})",
            f"stability/{g}/flex-rr",
            f"stability/{g}/via-replan",
            "§7.2.2, Theorem 4: stability degrades only when the DMAP has no solution",
        )
        for g in ("rover-hard", "driverlog", "zenotravel")
    )
    return out


def _scaling_orderings() -> list[Ordering]:
    out: list[Ordering] = []
    for campaign, figs in (
        ("scaling", {"rover": "7.8", "driverlog": "7.9"}),
        ("optimise", {"rover": "7.10", "driverlog": "7.11"}),
    ):
        for domain, fig in figs.items():
            last = len(LENGTH_CLASSES[domain]) - 1
            out.append(
                Ordering(
                    f"Fig. {fig}",
                    f"the longest DMAPs fail more often than the shortest ({domain}, {campaign})",
                    f"{campaign}-bucket/{domain}/{{backend}}/{last}/{_FAIL}",
                    f"{campaign}-bucket/{domain}/{{backend}}/0/{_FAIL}",
                    "§7.3, §7.4: performance degrades as the plan grows",
                )
            )
    for domain, fig in (("rover", "7.10"), ("driverlog", "7.11")):
        out.append(
            Ordering(
                f"Fig. {fig}",
                f"proving optimality is slower than answering the DMAP ({domain}: more very fast answers in §7.3 than in §7.4)",
                f"scaling-bucket/{domain}/{{backend}}/all/{_VF}",
                f"optimise-bucket/{domain}/{{backend}}/all/{_VF}",
                '§7.4: "nothing comes for nothing, and the class of problems solved efficiently shrinks"',
            )
        )
    return out


def _kernel_orderings() -> list[Ordering]:
    out = [
        Ordering(
            f"Fig. {fig}",
            f"kernel replanning takes less CPU time than replanning from scratch ({variant}, mean over cases)",
            f"kernel-cpu/{variant}/scratch",
            f"kernel-cpu/{variant}/kernel",
            '§8.5.1: "the repair mechanism outperforms the replanning from scratch in all cases we tested"',
        )
        for fig, variant in (("8.1", "normal"), ("8.2", "hard"))
    ]
    out.append(
        Ordering(
            "Fig. 8.4",
            "kernel replanning gives shorter plans than replanning from scratch (hard, mean over cases)",
            "kernel-length/hard/scratch",
            "kernel-length/hard/kernel",
            '§8.5.2: "In the hard domain we have noted that repair performed even better than replanning from scratch"',
        )
    )
    return out


#: Every ordering the text of Ch. 7 and §8.5 claims, checked by :mod:`flexrr.figures.compare`.
ORDERINGS: tuple[Ordering, ...] = (
    *_competence_orderings(),
    *_cpu_orderings(),
    *_stability_orderings(),
    *_scaling_orderings(),
    *_kernel_orderings(),
)


# ---------------------------------------------------------------- the experiments, for the report


@dataclass(frozen=True, slots=True)
class Experiment:
    """One campaign as the report explains it: what ran, in which configurations, with which budgets."""

    campaign: str
    title: str
    section: str
    what: str
    configs: str
    budgets: str
    bench: str


EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment(
        "competence",
        "FLEX-RR vs replanning from scratch: competence, CPU time and stability",
        "§7.2",
        "Each case is a generated problem, its plan and a noise seed under which the plan becomes partially valid at "
        "least once during execution (never invalid). The plan is executed in the simulator with noised numeric "
        "effects and supervised until the goal is reached or the repair fails. ZenoTravel (81 cases), DriverLog "
        "hard-numeric MMA (60), Planetary Rover (45 medium + 36 hard) in the thesis.",
        "FLEX-RR (predictor + ReCon + Replan), FLEX-R (Replan switched off), FLEX-REPLAN (ReCon switched off).",
        "; ".join(f"{k}: {v}" for k, v in COMPETENCE_BUDGETS_S.items())
        + " (§7.2.1). Stability costs: "
        + STABILITY_COSTS,
        "flexrr bench competence",
    ),
    Experiment(
        "scaling",
        "FLEX-R scaling up",
        "§7.3",
        "ReCon alone solves the DMAP of a growing plan from step 0. A case succeeds when ReCon answers (a "
        "reconfiguration, or a proof that none exists) within the limit. "
        + " ".join(f"{d}: {s}." for d, s in SCALING_SUITES.items()),
        "One row per ReCon backend.",
        SCALING_BUDGET,
        "flexrr bench scaling",
    ),
    Experiment(
        "optimise",
        "Handling optimisation criteria",
        "§7.4",
        "The §7.3 suites, solved with an objective; a success is a proof of optimality within the limit. "
        + " ".join(f"{d}: {o}." for d, o in OBJECTIVES.items()),
        "One row per ReCon backend.",
        SCALING_BUDGET,
        "flexrr bench optimise",
    ),
    Experiment(
        "kernel-replanning",
        "Kernel replanning vs replanning from scratch",
        "§8.5",
        "The 7 hardest IPC-2002 numeric ZenoTravel problems, each executed under 5 amounts of fuel noise, in the "
        "normal domain and in a hard one where aircraft refuel only at stations. At the first step where the "
        "kernels say the plan is no longer valid, the repair problem is solved by a patch to the kernel followed by "
        "the old plan, and by replanning from scratch.",
        "kernel (kernel replanning, §8.4.3) and scratch (replanning from scratch).",
        "The thesis states no budget for §8.5; see the command below for flexrr's.",
        "flexrr bench kernel-replanning",
    ),
)

EXPERIMENT_BY_CAMPAIGN: Mapping[str, Experiment] = {e.campaign: e for e in EXPERIMENTS}
