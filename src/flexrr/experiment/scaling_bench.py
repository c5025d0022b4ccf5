"""``bench/recon_scaling.py`` as a campaign: one timed ReCon call from step 0 per (case, backend), §7.3/§7.4.

A job is one case of ``flexrr.generate.scaling_suite`` (or ``extended_suite``)
and one backend; :func:`scaling_bench_job` runs it in a worker process and
times compiling the plan's DMAP model, solving from the observed state and
re-checking (wall and CPU), after warming the backend up once per process on
a small case (its imports) so the first case does not pay them. Rows are
stored as jobs end, so a run on the same database resumes. :func:`report`
prints the thesis' six buckets per length class beside the thesis' figures
(:data:`THESIS_CLASS`, read off its Figs. 7.8-7.11 and their text) and
the PASS/FAIL lines of the targets.
"""

from __future__ import annotations

import statistics
import time
from collections import Counter
from dataclasses import dataclass, replace
from typing import IO

from flexrr.experiment.campaign import ANSWERED, BUCKETS, LENGTH_CLASSES
from flexrr.experiment.cases import Job, load_generated, scaling_generated
from flexrr.experiment.params import ReconScalingParams
from flexrr.experiment.row import ReconScalingStats, RowOutcome, RunRow
from flexrr.generate import Generated, extended_suite, scaling_suite

CAMPAIGN = "recon-scaling"
EXTENDED_CLASSES = ((1, 125), (126, 175), (176, 10**9))
OBJECTIVE = {"rover": "comm_cost", "driverlog": "fuel-used", "zenotravel": "total-fuel-used"}
MARGIN_S = 30.0  # a job is killed at twice its budget and this

# The thesis' figures per length class (Choco, 2.53 GHz Core 2 Duo, 60 s): what Figs. 7.8-7.11 and their text say.
THESIS_CLASS: dict[tuple[str, bool], dict[tuple[int, int], str]] = {
    ("rover", False): {
        (1, 10): "100 % very fast",
        (11, 20): "stable: mostly very fast, few > 1 s",
        (21, 30): "60-75 % very fast, 10-30 % fail",
        (31, 40): "60-75 % very fast, 10-30 % fail",
        (41, 50): "60-75 % very fast, ~30 % fail",
    },
    ("driverlog", False): {
        (1, 15): "100 % very fast",
        (16, 30): "efficient (degrades slowly)",
        (31, 45): "degrades slowly",
        (46, 60): "degrades slowly",
        (61, 75): "2 plans unanswered",
    },
    ("rover", True): {
        (1, 10): "efficient (mostly very fast)",
        (11, 20): "extra time: fast/normal buckets",
        (21, 30): "success 'still quite high'",
        (31, 40): "success 'still quite high'",
        (41, 50): "success 'still quite high'",
    },
    ("driverlog", True): {
        (1, 15): "100 % very fast",
        (16, 30): "most <= 5 s, 2 % ~15 s",
        (31, 45): "most <= 5 s, 2 % ~15 s",
        (46, 60): "degrades",
        (61, 75): "degrades beyond 60 actions",
    },
}
THESIS_SIZE = {"rover": "1500 variables / 1783 constraints", "driverlog": "838 variables / 923 constraints"}


@dataclass
class Row:
    domain: str
    name: str
    length: int
    backend: str
    answer: str
    seconds: float
    cpu_seconds: float
    optimal: bool | None
    changed: int | None
    variables: int
    constraints: int
    nodes: int
    detail: str


def bucket(seconds: float, answered: bool) -> str:
    if not answered:
        return "failure"
    for name, limit in BUCKETS:
        if seconds <= limit:
            return name
    return "failure"


def run_case(gen: Generated, backend: str, timeout: float, optimise: bool) -> Row:
    """One timed ReCon call from step 0 on ``gen``'s plan."""
    from flexrr.lang.model import FluentTerm
    from flexrr.recon.dmap import Dmap
    from flexrr.recon.reconfigure import reconfigure
    from flexrr.recon.result import Answer
    from flexrr.task.ground import compile_expression

    task, plan = load_generated(gen)
    objective = None
    if optimise:
        expr = compile_expression(task, FluentTerm(OBJECTIVE[gen.domain], ()))
        objective = ("minimize", expr, f"({OBJECTIVE[gen.domain]})")
    t0, c0 = time.perf_counter(), time.process_time()
    dmap = Dmap(task, plan)
    result = reconfigure(
        task, plan, 0, task.init, backend=backend, timeout_s=timeout, objective=objective, dmap=dmap
    )
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    if backend == "portfolio":  # the workers' CPU time (reconfigure's cpu_s counts waited-for children)
        cpu = max(cpu, float(result.stats.get("cpu_s", 0.0)))
    answered = result.status in (Answer.RECONFIGURED, Answer.INFEASIBLE, Answer.ALREADY_VALID)
    if result.status is Answer.RECONFIGURED and not result.optimal:
        answered = False  # fewest changes (or the objective's optimum) not proven
    answer = result.status.value if answered or result.status is not Answer.RECONFIGURED else "not-proven"
    stats = result.stats
    return Row(
        gen.domain,
        gen.name,
        gen.plan_length,
        backend,
        answer,
        seconds,
        cpu,
        result.optimal,
        result.changed,
        int(stats.get("modality_variables", 0)) + int(stats.get("numeric_variables", 0)),
        int(stats.get("constraints", 0)),
        int(stats.get("nodes", 0)),
        result.detail,
    )


_WARM: set[tuple[str, bool]] = set()


def scaling_bench_job(job: Job) -> RunRow:
    """The row of one (case, backend) job; the backend is warmed up first in a fresh worker."""
    p = job.params_as(ReconScalingParams)
    optimise = p.optimise
    if (job.config, optimise) not in _WARM:
        run_case(scaling_suite("rover", smoke=True)[5], job.config, 10.0, optimise)
        _WARM.add((job.config, optimise))
    r = run_case(scaling_generated(job), job.config, p.timeout, optimise)
    return replace(
        job.row(RowOutcome(r.answer), r.detail),
        cpu_s=r.cpu_seconds,
        optimal=r.optimal,
        variables=r.variables,
        constraints=r.constraints,
        stats=ReconScalingStats(r.name, r.answer, r.seconds, r.changed, r.nodes),
    )


def row_of(row: RunRow) -> Row:
    """The :class:`Row` of a stored row (an ``error`` or ``timeout`` row of a killed job: not answered)."""
    s = row.stats if isinstance(row.stats, ReconScalingStats) else None
    seconds = s.seconds if s is not None else (row.wall_s or 0.0)
    cpu = row.cpu_s if row.cpu_s is not None else seconds
    return Row(
        row.domain,
        row.case_id if s is None else s.name,
        row.plan_length or 0,
        row.config,
        row.outcome.value if s is None else s.answer,
        seconds,
        cpu,
        row.optimal,
        None if s is None else s.changed,
        row.variables or 0,
        row.constraints or 0,
        0 if s is None else s.nodes,
        row.reason or "",
    )


@dataclass(frozen=True, slots=True)
class Choice:
    """What a bench run selects: domains, backends, budget, §7.4 or not, extended suite, smoke."""

    domains: tuple[str, ...]
    backends: tuple[str, ...]
    timeout: float
    optimise: bool
    extended: bool
    smoke: bool


def scaling_bench_jobs(choice: Choice) -> list[Job]:
    """Every (case, backend) job of ``choice``, domain by domain, backend by backend, in suite order."""
    jobs = []
    mode = "optimise" if choice.optimise else "fewest"
    for domain in choice.domains:
        if choice.extended:
            suite = extended_suite(domain, per_size=1 if choice.smoke else 3)
        else:
            suite = scaling_suite(domain, smoke=choice.smoke)
        for backend in choice.backends:
            for g in suite:
                case = f"{g.name}/{mode}/{choice.timeout:g}s"
                params = ReconScalingParams(choice.timeout, choice.optimise)
                limit = 2 * choice.timeout + MARGIN_S
                jobs.append(
                    Job(
                        CAMPAIGN,
                        choice.smoke,
                        case,
                        backend,
                        domain,
                        "",
                        limit,
                        g.size,
                        g.seed,
                        plan_length=g.plan_length,
                        params=params,
                    )
                )
    return jobs


def classes_of(domain: str, extended: bool) -> tuple[tuple[int, int], ...]:
    return EXTENDED_CLASSES if extended else LENGTH_CLASSES.get(domain, ((1, 10**9),))


@dataclass(frozen=True, slots=True)
class BackendFigures:
    """One (domain, backend) of :func:`report`: answers, share within 100 ms, wall and CPU times, model size."""

    cases: int
    answered: int
    kinds: dict[str, int]
    within_100ms: float
    over_1s: int
    median_s: float
    max_s: float
    median_cpu_s: float
    max_cpu_s: float
    mean_variables: float
    mean_constraints: float


def report(
    rows: list[Row], optimise: bool, extended: bool, out: IO[str]
) -> tuple[dict[str, BackendFigures], list[str]]:
    """Print the tables; return the figures by ``domain/backend`` and the PASS/FAIL lines."""
    summary: dict[str, BackendFigures] = {}
    verdicts: list[str] = []
    for domain, backend in sorted({(r.domain, r.backend) for r in rows}):
        mine = [r for r in rows if r.domain == domain and r.backend == backend]
        answered = [r for r in mine if r.answer in ANSWERED]
        goal = f" (optimise: minimise ({OBJECTIVE[domain]}))" if optimise else ""
        print(f"\n{domain} — backend {backend} — {len(mine)} cases{goal}", file=out)
        header = f"{'length':>8} {'n':>4} " + " ".join(f"{n:>10}" for n, _ in BUCKETS) + f" {'failure':>8}"
        thesis = {} if extended else THESIS_CLASS.get((domain, optimise), {})
        print(header + ("   thesis (Choco, 60 s)" if thesis else ""), file=out)
        for lo, hi in classes_of(domain, extended):
            group = [r for r in mine if lo <= r.length <= hi]
            if not group:
                continue
            counts = Counter(bucket(r.seconds, r.answer in ANSWERED) for r in group)
            label = f"{lo}-{hi}" if hi < 10**9 else f"{lo}+"
            cells = " ".join(f"{100 * counts[n] / len(group):>9.1f}%" for n, _ in BUCKETS)
            fail = 100 * counts["failure"] / len(group)
            print(f"{label:>8} {len(group):>4} {cells} {fail:>7.1f}%   {thesis.get((lo, hi), '')}", file=out)
        times = [r.seconds for r in mine]
        cpus = [r.cpu_seconds for r in mine]
        within_100ms = sum(1 for r in answered if r.seconds <= 0.1) / len(mine)
        over_1s = sum(1 for r in mine if r.seconds > 1.0)
        kinds = Counter(r.answer for r in mine)
        mean_vars = statistics.mean(r.variables for r in mine)
        mean_cons = statistics.mean(r.constraints for r in mine)
        print(
            f"answered {len(answered)}/{len(mine)} ({dict(kinds)}); <= 100 ms {100 * within_100ms:.1f} %; "
            f"> 1 s: {over_1s}; wall median {1000 * statistics.median(times):.1f} ms, "
            f"max {1000 * max(times):.0f} ms; CPU median {1000 * statistics.median(cpus):.1f} ms, "
            f"max {1000 * max(cpus):.0f} ms",
            file=out,
        )
        print(
            f"mean DMAP model {mean_vars:.0f} variables / {mean_cons:.0f} constraints "
            f"(thesis' Choco CSP: {THESIS_SIZE.get(domain, '-')})",
            file=out,
        )
        slowest = max(mine, key=lambda r: r.seconds)
        print(
            f"slowest: {slowest.name} ({slowest.length} actions) {slowest.seconds:.3f} s, "
            f"{slowest.answer}, {slowest.detail}",
            file=out,
        )
        verdicts.extend(_verdicts(domain, backend, mine, answered, optimise, extended))
        summary[f"{domain}/{backend}"] = BackendFigures(
            cases=len(mine),
            answered=len(answered),
            kinds=dict(kinds),
            within_100ms=within_100ms,
            over_1s=over_1s,
            median_s=statistics.median(times),
            max_s=max(times),
            median_cpu_s=statistics.median(cpus),
            max_cpu_s=max(cpus),
            mean_variables=mean_vars,
            mean_constraints=mean_cons,
        )
    return summary, verdicts


def _verdicts(
    domain: str, backend: str, mine: list[Row], answered: list[Row], optimise: bool, extended: bool
) -> list[str]:
    """PASS/FAIL per target, on wall-clock time (the target) and, in brackets, on CPU time."""
    where = f"{domain}/{backend}"

    def line(ok: bool, ok_cpu: bool, text: str, text_cpu: str) -> str:
        return f"{'PASS' if ok else 'FAIL'} {where}: {text}  [CPU time: {'PASS' if ok_cpu else 'FAIL'}, {text_cpu}]"

    def wall(r: Row) -> float:
        return r.seconds

    def cpu(r: Row) -> float:
        return r.cpu_seconds

    if optimise:
        upto50 = [r for r in mine if r.length <= 50]
        proven = [sum(1 for r in upto50 if r.answer in ANSWERED and t(r) <= 10.0) for t in (wall, cpu)]
        overall = sum(1 for r in mine if r.answer in ANSWERED and r.seconds <= 10.0)
        return [
            line(
                proven[0] == len(upto50),
                proven[1] == len(upto50),
                f"optimum (or infeasibility) proven within 10 s for {proven[0]}/{len(upto50)} cases "
                f"of <= 50 actions (target: all; all lengths: {overall}/{len(mine)})",
                f"{proven[1]}/{len(upto50)}",
            )
        ]
    if extended:
        fast = [sum(1 for r in answered if t(r) <= 5.0) for t in (wall, cpu)]
        return [
            line(
                fast[0] == len(mine),
                fast[1] == len(mine),
                f"{fast[0]}/{len(mine)} cases answered within 5 s (target: all)",
                f"{fast[1]}/{len(mine)}",
            )
        ]
    within = [sum(1 for r in answered if t(r) <= 0.1) for t in (wall, cpu)]
    over = [sum(1 for r in mine if t(r) > 1.0) for t in (wall, cpu)]
    share = [100 * w / len(mine) for w in within]
    return [
        line(
            len(answered) == len(mine),
            len(answered) == len(mine),
            f"{len(answered)}/{len(mine)} cases answered (target: all)",
            f"{len(answered)}/{len(mine)}",
        ),
        line(
            share[0] >= 95.0,
            share[1] >= 95.0,
            f"{share[0]:.1f} % within 100 ms (target: >= 95 %)",
            f"{share[1]:.1f} %",
        ),
        line(over[0] == 0, over[1] == 0, f"{over[0]} case(s) above 1 s (target: none)", f"{over[1]}"),
    ]
