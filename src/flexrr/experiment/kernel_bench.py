"""``bench/kernel_replanning.py`` as a campaign: §8.5's repairs, kernel / kernel+ / scratch, one job each.

A case is one IPC-2002 ZenoTravel problem (p14-p20), normal or hard domain,
at one fuel-noise level, exactly as the ``kernel-replanning`` campaign
builds it (:func:`flexrr.experiment.kernel_cases.kernel_task`, the same cached
original plan, the same seeded noise, the first step the kernels say is
not valid). A job repairs there in one configuration, in its own worker
process under a hard limit:

* ``kernel`` — the thesis (patch to Kⁱ, then scratch; :data:`THESIS`);
* ``kernel+`` — what the supervisor uses, with a bounded price: the kernels
  Kⁱ … Kⁱ⁺⁵, dead ends dropped by one relaxed exploration, raced against
  scratch with a 10 % CPU share after a 0.5 s head start, the repaired
  plan shortened by its kernels (:data:`PLUS`);
* ``scratch`` — replanning from scratch with the same planner.

The planning view of the task is compiled before the clock starts, for all
three alike; a worker keeps the last problem (task, plan, kernels) for its
next job, so jobs are listed problem by problem. :func:`report` prints per case kernel+ and scratch CPU and
their ratio, and the PASS/FAIL lines of §8.5's bounded price.
"""

from __future__ import annotations

import functools
import math
import statistics
from dataclasses import dataclass, replace
from typing import IO, Any

from flexrr.experiment.cases import (
    KERNEL_LEVELS,
    KERNEL_OVERHEAD,
    KERNEL_PROBLEMS,
    KERNEL_VARIANTS,
    Job,
    kernel_case_id,
)
from flexrr.experiment.params import KernelBenchParams
from flexrr.experiment.row import KernelStats, RowOutcome, RunRow
from flexrr.kernel.replan import ReplanOptions, bounded

CAMPAIGN = "kernel-bench"
CONFIGS = ("kernel", "kernel+", "scratch")
THESIS = ReplanOptions(timeout_s=30.0, scratch_timeout_s=170.0)
PLUS = bounded(THESIS)
PLAN_BUDGET_S = (
    900.0  # wall seconds for the original plan (not timed; cached); hard p20 needs minutes under load
)
OVERHEAD = KERNEL_OVERHEAD  # the price bound: kernel+ CPU <= scratch CPU × (1 + OVERHEAD)


@dataclass(frozen=True, slots=True)
class Choice:
    """What a bench run selects: domains, problems, noise levels, the benchmarks folder (None: shipped)."""

    variants: tuple[str, ...] = KERNEL_VARIANTS
    problems: tuple[int, ...] = KERNEL_PROBLEMS
    levels: tuple[float, ...] = KERNEL_LEVELS
    benchmarks: str | None = None
    smoke: bool = False


def kernel_bench_jobs(choice: Choice) -> list[Job]:
    """One job per (domain, problem, level, configuration), problem by problem (the plan is cached)."""
    jobs = []
    for variant in choice.variants:
        for problem in choice.problems:
            for level in choice.levels:
                for config in CONFIGS:
                    params = KernelBenchParams(problem, choice.benchmarks)
                    limit = 2 * (PLAN_BUDGET_S + THESIS.timeout_s + THESIS.scratch_timeout_s)
                    case = kernel_case_id(variant, problem, level)
                    jobs.append(
                        Job(CAMPAIGN, choice.smoke, case, config, "zenotravel", variant, limit, problem,
                            noise_level=level, params=params)
                    )  # fmt: skip
    return jobs


@functools.lru_cache(maxsize=1)
def _problem(variant: str, problem: int, benchmarks: str | None) -> tuple[Any, Any, Any]:
    """The grounded task, its original plan and the plan's kernels (kept for the worker's next job)."""
    from flexrr.experiment.kernel_cases import benchmarks_dir, kernel_task, original_plan, plan_key
    from flexrr.kernel.regress import compute_kernels

    task, text = kernel_task(variant, problem, benchmarks_dir(benchmarks))
    plan, _, _ = original_plan(task, plan_key(variant, problem, text), PLAN_BUDGET_S)
    return task, plan, compute_kernels(task, plan)


def kernel_bench_job(job: Job) -> RunRow:
    """The row of one job: the repair at the case's first failure in the job's configuration."""
    from flexrr.experiment.kernel_cases import checked_repair, execute_with_fuel_noise
    from flexrr.kernel.replan import RepairStatus, kernel_replan, replan_from_scratch
    from flexrr.plan.planner import relaxed_task

    params = job.params_as(KernelBenchParams)
    problem, level = params.problem, float(job.noise_level or 0.0)
    task, plan, kernels = _problem(job.variant, problem, params.benchmarks)
    found = execute_with_fuel_noise(task, plan, kernels, level, f"{job.variant}-{problem}-{level}")
    row = replace(job.row(RowOutcome.SOLVED), plan_length=len(plan))
    if found is None:
        stats = KernelStats(0.0, True, problem, None, RepairStatus.ALREADY_VALID.value, len(plan))
        return replace(row, reason="nothing to repair", cpu_s=0.0, final_length=len(plan), stats=stats)
    step, state = found
    relaxed_task(task)  # compiled before the clock starts, for every configuration
    if job.config == "scratch":
        result = replan_from_scratch(task, state, timeout_s=THESIS.scratch_timeout_s)
    else:
        result = kernel_replan(task, plan, step, state, kernels, THESIS if job.config == "kernel" else PLUS)
    solved = result.status in (RepairStatus.PATCHED, RepairStatus.REPLANNED)
    repair = checked_repair(task, state, result, job.config, solved)
    length = len(result.plan) if solved else None
    return replace(
        row,
        outcome=RowOutcome.SOLVED if solved else RowOutcome.UNSOLVED,
        reason=result.detail,
        cpu_s=result.cpu_s,
        final_length=length,
        stats=KernelStats(0.0, True, problem, step, result.status.value, length, repair),
    )


@dataclass(frozen=True, slots=True)
class Case:
    """One case's three repairs, as stored (a missing or killed job: no row)."""

    variant: str
    problem: int
    level: float
    rows: dict[str, RunRow]

    def cpu(self, config: str) -> float:
        row = self.rows.get(config)
        return math.inf if row is None or row.cpu_s is None else row.cpu_s

    def status(self, config: str) -> str:
        """The repair's status (patched, replanned, failed, already-valid), else the row's outcome."""
        row = self.rows.get(config)
        if row is None:
            return "missing"
        return row.stats.status if isinstance(row.stats, KernelStats) else row.outcome.value

    def length(self, config: str) -> int | None:
        row = self.rows.get(config)
        return None if row is None else row.final_length

    def reachable(self) -> bool:
        """Some kernel was reached: kernel or kernel+ patched the plan."""
        return "patched" in (self.status("kernel"), self.status("kernel+"))


def cases_of(rows: list[RunRow]) -> list[Case]:
    by: dict[tuple[str, int, float], dict[str, RunRow]] = {}
    for r in rows:
        key = (r.variant, int(r.size or 0), float(r.noise_level or 0.0))
        by.setdefault(key, {})[r.config] = r
    order = sorted(by, key=lambda k: (KERNEL_VARIANTS.index(k[0]), k[1], k[2]))
    return [Case(*k, by[k]) for k in order]


def report(cases: list[Case], out: IO[str]) -> list[str]:
    """Print one line per case and the summary; return the PASS/FAIL lines."""
    print(f"{'case':<22} {'kernel':>16} {'kernel+':>16} {'scratch':>16} {'k+/scratch':>10}", file=out)
    repaired = [c for c in cases if c.status("scratch") not in ("already-valid", "missing")]
    for c in cases:
        cells = " ".join(f"{c.status(k)[:8]:>8} {c.cpu(k):6.2f}s" for k in CONFIGS)
        ratio = c.cpu("kernel+") / c.cpu("scratch") if c in repaired and c.cpu("scratch") > 0 else math.nan
        print(f"{c.variant:>6} p{c.problem:02d} noise {c.level:4.2f} {cells} {ratio:10.3f}", file=out)
    verdicts = []
    for variant in sorted({c.variant for c in repaired}, key=KERNEL_VARIANTS.index):
        mine = [c for c in repaired if c.variant == variant]
        over = [c for c in mine if c.cpu("kernel+") > (1 + OVERHEAD) * c.cpu("scratch")]
        near = [c for c in mine if c.reachable()]
        slow = [c for c in near if c.cpu("kernel+") >= c.cpu("scratch")]
        ratios = [c.cpu("kernel+") / c.cpu("scratch") for c in mine if c.cpu("scratch") > 0]
        print(
            f"{variant}: {len(mine)} repairs; kernel+ median CPU {statistics.median(c.cpu('kernel+') for c in mine):.3f} s,"
            f" scratch {statistics.median(c.cpu('scratch') for c in mine):.3f} s, worst ratio {max(ratios):.3f};"
            f" patched: kernel {sum(c.status('kernel') == 'patched' for c in mine)},"
            f" kernel+ {sum(c.status('kernel+') == 'patched' for c in mine)}; mean plan length {_lengths(mine)}",
            file=out,
        )
        for label, bad, total in (
            (f"kernel+ CPU <= scratch CPU + {OVERHEAD:.0%} on every case", over, mine),
            ("kernel+ faster than scratch on every case where a kernel is reachable", slow, near),
        ):
            names = ", ".join(f"p{c.problem:02d}@{c.level:g}" for c in bad)
            verdicts.append(
                f"{'FAIL' if bad else 'PASS'} {variant}: {label}"
                f" ({len(total) - len(bad)}/{len(total)}{'; not: ' + names if bad else ''})"
            )
    return verdicts


def _lengths(cases: list[Case]) -> str:
    """Mean length of the plan run from the observed state, per configuration, over the cases all solved."""
    solved = [c for c in cases if all(c.length(k) for k in CONFIGS)]
    if not solved:
        return "-"
    means = [statistics.mean(c.length(k) or 0 for c in solved) for k in CONFIGS]
    return " / ".join(f"{m:.2f}" for m in means) + f" (kernel / kernel+ / scratch, {len(solved)} cases)"
