"""The planner benchmark's summary and report: coverage, times and lengths per problem set, and the targets.

:func:`summarise` turns the runs of :mod:`flexrr.experiment.planner_bench` into a
:class:`PlannerSummary`; :func:`print_report` prints it, :func:`result_doc` is the
``--json`` document of ``bench/planner.py`` (its keys as they always were).
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from enum import Enum

from flexrr.experiment.planner_bench import (
    ENHSP_PARAMS,
    IPC2023_SUITE,
    PORTFOLIO,
    TARGET_IPC,
    TIME_FLOOR_S,
    Case,
    Run,
)
from flexrr.plan.external import ENHSP_DEFAULT_PARAMS


@dataclass(frozen=True, slots=True)
class RunMeta:
    """What a run was: planners, workers, budgets (IPC, generated, grace), machine, wall time, notes."""

    planners: tuple[str, ...]
    workers: int
    cpus: int | None
    budget: float
    gen_budget: float
    grace: float
    wall_s: float
    python: str
    machine: str
    enhsp_params: dict[str, str]
    started: str
    pythonhashseed: str
    notes: tuple[str, ...]

    def as_json(self) -> dict[str, object]:
        return {**asdict(self), "planners": list(self.planners), "notes": list(self.notes)}


@dataclass(frozen=True, slots=True)
class Versus:
    """The built-in planner against ``other`` on the problems both solved."""

    other: str
    both_solved: int
    median_time_builtin: float | None
    median_time_other: float | None
    time_ratio_geomean: float | None
    length_ratio_geomean: float | None
    total_length_builtin: int
    total_length_other: int

    def as_json(self) -> dict[str, object]:
        return {
            "both_solved": self.both_solved,
            "median_time_builtin": self.median_time_builtin,
            f"median_time_{self.other}": self.median_time_other,
            "time_ratio_geomean": self.time_ratio_geomean,
            "length_ratio_geomean": self.length_ratio_geomean,
            "total_length_builtin": self.total_length_builtin,
            f"total_length_{self.other}": self.total_length_other,
        }


@dataclass(frozen=True, slots=True)
class DomainLine:
    """One problem set: per planner, problems solved, decided (solved or not refuted 'unsolvable'), median time."""

    domain: str
    problems: int
    coverage: dict[str, int]
    versus: dict[str, Versus]
    decided: dict[str, int]
    median_time: dict[str, float | None]
    known_solvable: int | None = None
    coverage_known_solvable: dict[str, int] | None = None
    group: str = ""  # the cases' group ("ipc2002", "ipc2023", "generated"; "mixed" for a total)
    errors: dict[str, int] = field(default_factory=dict)  # runs whose job failed (flexrr cannot load it...)
    same_as: tuple[str, ...] = ()  # the domains whose runs these are (shipped copies of the dataset's)

    @property
    def not_loaded(self) -> bool:
        """Every built-in run an error: flexrr cannot load the domain (no planner ran)."""
        return self.errors.get("builtin", 0) == self.problems > 0

    def as_json(self) -> dict[str, object]:
        doc: dict[str, object] = {
            "domain": self.domain,
            "group": self.group,
            "errors": self.errors,
            "same_as": list(self.same_as),
            "problems": self.problems,
            "coverage": self.coverage,
            "versus": {k: v.as_json() for k, v in self.versus.items()},
            "decided": self.decided,
            "median_time": self.median_time,
        }
        if self.known_solvable is not None:
            doc["known_solvable"] = self.known_solvable
            doc["coverage_known_solvable"] = self.coverage_known_solvable
        return doc


@dataclass(frozen=True, slots=True)
class Disagreement:
    """A problem some planners solved and others did not: each planner's answer in brief."""

    domain: str
    problem: str
    briefs: dict[str, str]

    def as_json(self) -> dict[str, object]:
        return {"domain": self.domain, "problem": self.problem, **self.briefs}


@dataclass(frozen=True, slots=True)
class InvalidPlan:
    """A plan a planner called a solution that the predictor refutes."""

    domain: str
    problem: str
    planner: str
    failure: str
    prediction: str | None
    length: int | None
    plan: str


@dataclass(frozen=True, slots=True)
class Refuted:
    """An 'unsolvable' answer on a problem another planner solved."""

    domain: str
    problem: str
    planner: str
    detail: str


@dataclass(frozen=True, slots=True)
class PlannerSummary:
    """Coverage, times and lengths per problem set; disagreements, invalid plans, refuted 'unsolvable's."""

    per_domain: tuple[DomainLine, ...]
    differences: tuple[Disagreement, ...]
    invalid_plans: tuple[InvalidPlan, ...]
    refuted_unsolvable: tuple[Refuted, ...]
    #: The planners and, with two or more ENHSP configurations, their per-problem best (:data:`PORTFOLIO`).
    columns: tuple[str, ...] = ()
    #: The IPC-2023 suite's total (the dataset's cases, or the shipped copies without the dataset).
    totals: tuple[DomainLine, ...] = ()

    def as_json(self) -> dict[str, object]:
        return {
            "columns": list(self.columns),
            "totals": [d.as_json() for d in self.totals],
            "per_domain": [d.as_json() for d in self.per_domain],
            "differences": [d.as_json() for d in self.differences],
            "invalid_plans": [asdict(d) for d in self.invalid_plans],
            "refuted_unsolvable": [asdict(d) for d in self.refuted_unsolvable],
        }


def meta(
    planners: Sequence[str],
    cases: Sequence[Case],
    notes: Sequence[str],
    workers: int,
    budgets: tuple[float, float, float],
    wall: float,
) -> RunMeta:
    """What a run was: planners, workers, ``budgets`` (IPC, generated, grace), machine, wall time, notes."""
    rewritten = sorted({c.domain for c in cases if c.meta.either_rewritten_to})
    either = [f"(either ...) types rewritten to named supertypes in {', '.join(rewritten)} (both planners)"]
    return RunMeta(
        planners=tuple(planners),
        workers=workers,
        cpus=os.cpu_count(),
        budget=budgets[0],
        gen_budget=budgets[1],
        grace=budgets[2],
        wall_s=wall,
        python=platform.python_version(),
        machine=platform.platform(),
        enhsp_params={"enhsp": f"{ENHSP_DEFAULT_PARAMS} (UP default)", **ENHSP_PARAMS},
        started=time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(time.time() - wall)),
        pythonhashseed=os.environ.get("FLEXRR_WORKER_HASHSEED", "0"),  # the workers'
        notes=tuple((either if rewritten else []) + list(notes)),
    )


def result_doc(
    runs: Sequence[Run], cases: Sequence[Case], planners: Sequence[str], meta: RunMeta
) -> dict[str, object]:
    """The JSON document of a run (``--json``, ``--out``): meta, summary, targets, cases and runs."""
    summary = summarise(runs, cases, planners)
    return {
        "meta": meta.as_json(),
        "summary": summary.as_json(),
        "targets": targets(summary, planners),
        "targets_missed": [t.text for t in missed(summary, planners)],
        "cases": [
            {
                "group": c.group,
                "domain": c.domain,
                "problem": c.problem,
                "budget": c.budget,
                **c.meta.as_json(),
            }
            for c in cases
        ],
        "runs": [
            {
                "domain": r.domain,
                "problem": r.problem,
                "planner": r.planner,
                "outcome": r.outcome,
                "time_s": r.time_s,
                "length": r.length,
                "budget": r.budget,
                **r.raw_json(),
            }
            for r in runs
        ],
    }


def _geomean(values: Sequence[float]) -> float | None:
    return math.exp(sum(math.log(v) for v in values) / len(values)) if values else None


RunsBy = dict[tuple[str, str, str], Run]


def enhsp_configs(planners: Sequence[str]) -> list[str]:
    """The ENHSP configurations among ``planners``."""
    return [p for p in planners if p.startswith("enhsp") and p != PORTFOLIO]


def columns(planners: Sequence[str]) -> list[str]:
    """The summary's columns: ``planners``, and :data:`PORTFOLIO` when two or more ENHSP configurations ran."""
    return [*planners, PORTFOLIO] if len(enhsp_configs(planners)) >= 2 else list(planners)


def portfolio_run(tried: Sequence[Run]) -> Run:
    """The virtual portfolio's run of one problem over the ENHSP configurations' runs ``tried``.

    Solved when one of them solved it, with the time and plan of the fastest that did; otherwise
    ``unsolvable`` when one said so (and none solved it), else the first's outcome.
    """
    solved = [r for r in tried if r.solved]
    if solved:
        best = min(solved, key=lambda r: (r.time_s if r.time_s is not None else math.inf, r.length or 0))
        return replace(best, planner=PORTFOLIO, reason=f"by {best.planner}")
    proved = [r for r in tried if r.outcome == "unsolvable"]
    return replace(proved[0] if proved else tried[0], planner=PORTFOLIO)


def summarise(runs: Sequence[Run], cases: Sequence[Case], planners: Sequence[str]) -> PlannerSummary:
    """Coverage, times and lengths per problem set and for the IPC-2023 suite (``totals``: the dataset's
    cases, or the shipped copies when the dataset was not run); disagreements, invalid plans, refuted
    'unsolvable's. With two or more ENHSP configurations their per-problem best, :data:`PORTFOLIO`, is a column.
    """
    by: RunsBy = {(r.domain, r.problem, r.planner): r for r in runs}
    cols = columns(planners)
    if PORTFOLIO in cols:
        configs = enhsp_configs(planners)
        for c in cases:
            by[(c.domain, c.problem, PORTFOLIO)] = portfolio_run(
                [by[(c.domain, c.problem, p)] for p in configs]
            )
    domains = list(dict.fromkeys(c.domain for c in cases))
    per_domain = tuple(
        _domain_line(domain, [c for c in cases if c.domain == domain], cols, by) for domain in domains
    )
    suite = [c for c in cases if c.group == IPC2023_SUITE and not c.meta.same_as]
    totals = (_domain_line(f"total {IPC2023_SUITE}", suite, cols, by),) if suite else ()
    return PlannerSummary(per_domain, *_exceptions(runs, cases, planners, by), tuple(cols), totals)


def _versus(problems: list[Case], other: str, by: RunsBy) -> Versus:
    both = [
        (by[(c.domain, c.problem, "builtin")], by[(c.domain, c.problem, other)])
        for c in problems
        if by[(c.domain, c.problem, "builtin")].solved and by[(c.domain, c.problem, other)].solved
    ]
    tb = [max(b.time_s or 0.0, TIME_FLOOR_S) for b, _ in both]
    to = [max(o.time_s or 0.0, TIME_FLOOR_S) for _, o in both]
    lengths = [(b.length, o.length) for b, o in both if b.length and o.length]
    return Versus(
        other=other,
        both_solved=len(both),
        median_time_builtin=statistics.median(tb) if tb else None,
        median_time_other=statistics.median(to) if to else None,
        time_ratio_geomean=_geomean([o / b for b, o in zip(tb, to, strict=True)]),
        length_ratio_geomean=_geomean([o / b for b, o in lengths]),
        total_length_builtin=sum(b for b, _ in lengths),
        total_length_other=sum(o for _, o in lengths),
    )


def _domain_line(domain: str, problems: list[Case], planners: Sequence[str], by: RunsBy) -> DomainLine:
    def run(c: Case, p: str) -> Run:
        return by[(c.domain, c.problem, p)]

    # decided: solved, or declared unsolvable with no other planner finding a valid plan
    refuted = {(c.domain, c.problem) for c in problems if any(run(c, p).solved for p in planners)}
    median_time: dict[str, float | None] = {}
    for p in planners:
        times = [t for c in problems if run(c, p).solved and (t := run(c, p).time_s) is not None]
        median_time[p] = statistics.median(times) if times else None
    known = [c for c in problems if c.meta.reference in ("plan-valid", "witness-valid", "recon-valid")]
    versus = {}
    if "builtin" in planners:
        versus = {other: _versus(problems, other, by) for other in planners if other != "builtin"}
    groups = {c.group for c in problems}
    return DomainLine(
        domain=domain,
        problems=len(problems),
        coverage={p: sum(1 for c in problems if run(c, p).solved) for p in planners},
        versus=versus,
        decided={
            p: sum(
                1
                for c in problems
                if run(c, p).solved
                or (run(c, p).outcome == "unsolvable" and (c.domain, c.problem) not in refuted)
            )
            for p in planners
        },
        median_time=median_time,
        known_solvable=len(known) if known else None,
        coverage_known_solvable={p: sum(1 for c in known if run(c, p).solved) for p in planners}
        if known
        else None,
        group=groups.pop() if len(groups) == 1 else "mixed",
        errors={p: sum(1 for c in problems if run(c, p).outcome == "error") for p in planners},
        same_as=tuple(sorted({c.meta.same_as.split("/")[0] for c in problems if c.meta.same_as})),
    )


def _exceptions(
    runs: Sequence[Run], cases: Sequence[Case], planners: Sequence[str], by: RunsBy
) -> tuple[tuple[Disagreement, ...], tuple[InvalidPlan, ...], tuple[Refuted, ...]]:
    """Problems where exactly one planner of a pair succeeded, invalid plans, unsolvable claims refuted."""
    differences: list[Disagreement] = []
    for c in cases:
        outcomes = {p: by[(c.domain, c.problem, p)] for p in planners}
        if len({r.solved for r in outcomes.values()}) > 1:
            differences.append(Disagreement(c.domain, c.problem, {p: _brief(r) for p, r in outcomes.items()}))
    invalid = tuple(
        InvalidPlan(r.domain, r.problem, r.planner, r.failure, r.prediction, r.length, r.plan)
        for r in runs
        if r.outcome == "invalid"
    )
    refuted: list[Refuted] = []
    for c in cases:
        tried = [by[(c.domain, c.problem, p)] for p in planners]
        if any(r.solved for r in tried):
            refuted += [
                Refuted(c.domain, c.problem, r.planner, r.detail) for r in tried if r.outcome == "unsolvable"
            ]
    return tuple(differences), invalid, tuple(refuted)


def _brief(run: Run) -> str:
    if run.solved:
        return f"solved {run.time_s:.2f}s len {run.length}"
    t = f" {run.time_s:.1f}s" if run.time_s is not None else ""
    detail = run.failure or run.detail
    return f"{run.outcome}{t}" + (f" ({detail})" if detail else "")


class Verdict(Enum):
    MET = "met"
    MISSED = "NOT met"
    INFO = "info"  # a figure, not a target


@dataclass(frozen=True, slots=True)
class Target:
    """One of the issue's targets checked against a run (or a figure stated next to them)."""

    text: str
    verdict: Verdict

    @property
    def line(self) -> str:
        return self.text if self.verdict is Verdict.INFO else f"{self.text} {self.verdict.value}"


def _met(ok: bool) -> Verdict:
    return Verdict.MET if ok else Verdict.MISSED


def targets(summary: PlannerSummary, planners: Sequence[str]) -> list[str]:
    """The issue's targets, checked against this run, as lines."""
    return [t.line for t in checks(summary, planners)]


def missed(summary: PlannerSummary, planners: Sequence[str]) -> list[Target]:
    """The targets this run misses (``bench/planner.py`` exits 1 when there is one)."""
    return [t for t in checks(summary, planners) if t.verdict is Verdict.MISSED]


def checks(summary: PlannerSummary, planners: Sequence[str]) -> list[Target]:
    """The issue's targets: IPC-2002, the generated problems, the IPC-2023 suite (:func:`ipc2023_checks`)."""
    if "builtin" not in planners:
        return []
    out: list[Target] = []
    rows = {r.domain: r for r in summary.per_domain}
    for other in (p for p in planners if p != "builtin"):
        for domain in TARGET_IPC:
            if domain in rows:
                cov, n = rows[domain].coverage, rows[domain].problems
                out.append(
                    Target(
                        f"IPC {domain}: builtin {cov['builtin']}/{n} vs {other} {cov[other]}/{n} "
                        f"-> target (builtin >= {other})",
                        _met(cov["builtin"] >= cov[other]),
                    )
                )
    return out + _generated_checks(summary.per_domain) + ipc2023_checks(summary, planners)


#: The generated §7.2 set run whole (four sets, three seeds a size) and issue 18's bar for it.
GENERATED_TOTAL = 108
GENERATED_TARGET = 100


def _generated_checks(per_domain: Sequence[DomainLine]) -> list[Target]:
    gen = [r for r in per_domain if r.domain.startswith("gen-")]
    if not gen:
        return []
    solved = sum(r.coverage["builtin"] for r in gen)
    total = sum(r.problems for r in gen)
    decided = sum(r.decided["builtin"] for r in gen)
    # issue 18: >= 100 of the 108 of the whole set (four of them have no plan: rover n5 s0 and n5 s2, medium
    # and hard); a part of the set (one domain, --smoke, fewer seeds) is reported, not judged
    whole = total == GENERATED_TOTAL
    out = [
        Target(
            f"generated: builtin {solved}/{total}"
            + (f" -> target (>= {GENERATED_TARGET} of {GENERATED_TOTAL})" if whole else ""),
            _met(solved >= GENERATED_TARGET) if whole else Verdict.INFO,
        ),
        Target(
            f"generated, solved or declared unsolvable (not refuted): builtin {decided}/{total}", Verdict.INFO
        ),
    ]
    known = sum(r.known_solvable or 0 for r in gen)
    if known:
        ksolved = sum((r.coverage_known_solvable or {}).get("builtin", 0) for r in gen)
        out.append(
            Target(
                "generated, known solvable (generator plan or witness valid, or ReCon reconfigures the plan): "
                f"builtin {ksolved}/{known}",
                Verdict.INFO,
            )
        )
    return out


def ipc2023_checks(summary: PlannerSummary, planners: Sequence[str]) -> list[Target]:
    """Issue 18's IPC-2023 targets: per domain, builtin >= the best ENHSP configuration; in total,
    builtin >= the per-problem best of ENHSP's configurations; every built-in plan valid.

    A domain flexrr cannot load (every built-in run an error, so no planner ran) misses its target.
    """
    configs = enhsp_configs(planners)
    rows = [r for r in summary.per_domain if r.group == IPC2023_SUITE]
    if "builtin" not in planners or not configs or not rows:
        return []
    out: list[Target] = []
    for r in rows:
        cov, n = r.coverage, r.problems
        best = max(configs, key=lambda p: cov[p])
        note = " (flexrr cannot load it: every run an error)" if r.not_loaded else ""
        out.append(
            Target(
                f"IPC-2023 {r.domain}: builtin {cov['builtin']}/{n} vs best ENHSP configuration "
                f"{best} {cov[best]}/{n}{note} -> target (builtin >= it)",
                _met(cov["builtin"] >= cov[best] and not r.not_loaded),
            )
        )
    for t in summary.totals:
        cov, n = t.coverage, t.problems
        against = PORTFOLIO if PORTFOLIO in cov else configs[0]
        bar = cov[PORTFOLIO] if PORTFOLIO in cov else max(cov[p] for p in configs)
        out.append(
            Target(
                f"IPC-2023 total: builtin {cov['builtin']}/{n} vs per-problem best of "
                f"{', '.join(configs)} {bar}/{n} -> target (builtin >= it)",
                _met(cov["builtin"] >= bar),
            )
        )
        if against in t.versus:
            out.append(Target(_ratios_text(t.versus[against]), Verdict.INFO))
    names = {r.domain for r in rows}
    invalid = [d for d in summary.invalid_plans if d.domain in names]
    own = [d for d in invalid if d.planner == "builtin"]
    out.append(
        Target(f"IPC-2023: {len(own)} invalid built-in plan(s) -> target (every plan valid)", _met(not own))
    )
    if others := len(invalid) - len(own):
        out.append(
            Target(f"IPC-2023: {others} ENHSP plan(s) flexrr's predictor rejects (not solved)", Verdict.INFO)
        )
    return out


def _ratios_text(v: Versus) -> str:
    def fmt(x: float | None) -> str:
        return "-" if x is None else f"{x:.2f}"

    return (
        f"IPC-2023 total, on the {v.both_solved} problems both solved: geometric-mean time ratio "
        f"({v.other} / builtin) {fmt(v.time_ratio_geomean)}, plan-length ratio {fmt(v.length_ratio_geomean)}"
    )


def markdown_table(summary: PlannerSummary, planners: Sequence[str]) -> str:
    """The per-domain coverage table as markdown (for the README): one column per planner, the virtual
    portfolio's, and the time and plan-length ratios (geometric means, other / builtin, over the problems
    both solved, their number in brackets) against the portfolio (or the only ENHSP configuration)."""
    cols = list(summary.columns or planners)
    configs = enhsp_configs(planners)
    against = PORTFOLIO if PORTFOLIO in cols else (configs[0] if configs else None)
    ratios = against is not None and "builtin" in planners
    head = ["domain", "n", *(f"`{c}`" for c in cols)]
    if ratios:
        head += [f"time ratio vs `{against}`", f"length ratio vs `{against}`"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] + ["---:"] * (len(head) - 1)) + "|"]
    for row in [*summary.per_domain, *summary.totals]:
        cells = [row.domain, str(row.problems), *(str(row.coverage[c]) for c in cols)]
        cells[0] += " (not loaded)" if row.not_loaded else ""
        cells[0] += f" (= {', '.join(row.same_as)})" if row.same_as else ""
        if ratios:
            v = row.versus.get(str(against))
            cells += [
                _ratio_cell(v, v.time_ratio_geomean if v else None),
                _ratio_cell(v, v.length_ratio_geomean if v else None),
            ]
        if row.domain.startswith("total"):
            cells = [f"**{c}**" for c in cells]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _ratio_cell(v: Versus | None, value: float | None) -> str:
    return "-" if v is None or value is None else f"{value:.2f} ({v.both_solved})"


# --------------------------------------------------------------------------- printing


def _fmt_time(t: float | None) -> str:
    return "-" if t is None else (f"{t:.3f}" if t < 10 else f"{t:.1f}")


def _print_runs(runs: Sequence[Run], cases: Sequence[Case], planners: Sequence[str]) -> None:
    by = {(r.domain, r.problem, r.planner): r for r in runs}
    head = f"{'domain':24s} {'problem':24s}" + "".join(
        f" | {p + ' status':>16s} {'time s':>7s} {'len':>4s}" for p in planners
    )
    print(head)
    print("-" * len(head))
    for c in cases:
        line = f"{c.domain:24s} {c.problem:24s}"
        for p in planners:
            r = by[(c.domain, c.problem, p)]
            length = "" if r.length is None else str(r.length)
            line += f" | {r.outcome:>16s} {_fmt_time(r.time_s):>7s} {length:>4s}"
        print(line)
    print()


def _print_domains(summary: PlannerSummary, planners: Sequence[str]) -> None:
    print(
        "Per domain (times: wall seconds around solve(); 'median s': over the problems that planner solved;"
    )
    print("in the second table, medians and ratios over problems both solved;")
    print(
        "ratio = other / builtin, geometric mean; > 1 means the built-in planner is faster / its plans shorter)"
    )
    cols = list(summary.columns or planners)
    rows = [*summary.per_domain, *summary.totals]
    print(f"{'domain':24s} {'n':>3s}" + "".join(f" {p + ' cov':>13s} {'median s':>8s}" for p in cols))
    for row in rows:
        print(_domain_text(row, cols))
    print()
    vs_head = f"{'domain':24s} {'other':15s} {'both':>4s} {'med builtin':>11s} {'med other':>10s} {'time ratio':>10s} {'len ratio':>9s}"
    print(vs_head)
    for row in rows:
        for other, v in row.versus.items():
            ratio = "-" if v.time_ratio_geomean is None else f"{v.time_ratio_geomean:.2f}"
            lratio = "-" if v.length_ratio_geomean is None else f"{v.length_ratio_geomean:.2f}"
            print(
                f"{row.domain:24s} {other:15s} {v.both_solved:4d} {_fmt_time(v.median_time_builtin):>11s} "
                f"{_fmt_time(v.median_time_other):>10s} {ratio:>10s} {lratio:>9s}"
            )
    print()


def _domain_text(row: DomainLine, cols: Sequence[str]) -> str:
    line = f"{row.domain:24s} {row.problems:3d}"
    line += "".join(f" {row.coverage[p]:>13d} {_fmt_time(row.median_time[p]):>8s}" for p in cols)
    dec = row.decided
    if any(dec[p] != row.coverage[p] for p in cols):
        line += "   (solved or unsolvable: " + ", ".join(f"{p} {dec[p]}" for p in cols) + ")"
    if row.known_solvable is not None:
        ks = row.coverage_known_solvable or {}
        line += f"   (known solvable {row.known_solvable}: " + ", ".join(f"{p} {ks[p]}" for p in cols) + ")"
    if row.not_loaded:
        line += "   (every run an error: flexrr cannot load the domain)"
    if row.same_as:
        line += f"   (same files as {', '.join(row.same_as)}: its runs)"
    return line


def print_report(
    runs: Sequence[Run],
    cases: Sequence[Case],
    planners: Sequence[str],
    summary: PlannerSummary,
    meta: RunMeta,
) -> None:
    _print_runs(runs, cases, planners)
    _print_domains(summary, planners)
    _print_exceptions(summary, planners)
    lines = targets(summary, planners)
    if lines:
        print("Targets:")
        for line in lines:
            print("  " + line)
        print()
    print(
        f"workers {meta.workers} on {meta.cpus} CPU(s) (parallel runs share the cores), "
        f"budget {meta.budget} s (generated {meta.gen_budget} s), grace {meta.grace} s, "
        f"wall time {meta.wall_s:.0f} s"
    )
    for note in meta.notes:
        print("note: " + note)


def _print_listing(title: str, lines: list[str]) -> None:
    if lines:
        print(title)
        for line in lines:
            print(line)
        print()


def _print_exceptions(summary: PlannerSummary, planners: Sequence[str]) -> None:
    _print_listing(
        "Problems where the planners disagree on success:",
        [
            f"  {d.domain}/{d.problem}: " + "; ".join(f"{p}: {d.briefs[p]}" for p in planners)
            for d in summary.differences
        ],
    )
    _print_listing(
        "INVALID plans (counted as failures):",
        [f"  {d.domain}/{d.problem} {d.planner}: {d.prediction}, {d.failure}" for d in summary.invalid_plans],
    )
    if not summary.invalid_plans:
        print("Every plan found was replayed with flexrr's predictor from the initial state: all valid.")
        print()
    _print_listing(
        "'Unsolvable' answers refuted by another planner's valid plan:",
        [f"  {d.domain}/{d.problem} {d.planner}: {d.detail}" for d in summary.refuted_unsolvable],
    )
