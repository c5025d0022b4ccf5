"""``bench/reserve.py`` as a campaign: FLEX-RR on the §7.2 suite once per reserve size.

The jobs are the ``competence`` campaign's FLEX-RR jobs, one copy per
reserve (``params.reserve``, case ids ``<case>@<reserve>``), stored as
the campaign ``reserve``; :func:`summarise` gives, per domain and reserve,
competence, mean stability of the successes, reconfigurations, replans, the
median proactive CPU per run and the failing cases.
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from flexrr.experiment.cases import Job, Selection, jobs_for
from flexrr.experiment.params import CompetenceParams
from flexrr.experiment.row import CompetenceStats, RowOutcome, RunRow

CAMPAIGN = "reserve"


def reserve_jobs(selection: Selection, reserves: Sequence[float]) -> list[Job]:
    """The FLEX-RR jobs of ``selection``'s §7.2 suite, once per reserve, reserve by reserve."""
    base = [j for j in jobs_for("competence", selection) if j.config == "flex-rr"]
    return [
        replace(
            j,
            campaign=CAMPAIGN,
            case_id=f"{j.case_id}@{r:g}",
            params=replace(j.params_as(CompetenceParams), reserve=r),
        )
        for r in reserves
        for j in base
    ]


@dataclass(frozen=True, slots=True)
class ReserveCase:
    """One FLEX-RR run at one reserve: solved or not, its stability, repairs and proactive CPU."""

    group: str
    reserve: float
    case: str
    success: bool
    stability: float | None
    reconfigurations: int
    replans: int
    proactive_cpu_s: float


@dataclass(frozen=True, slots=True)
class ReserveLine:
    """One (domain, reserve) of ``bench/reserve.py``'s table."""

    group: str
    reserve: float
    solved: int
    cases: int
    stability: float | None
    reconfigurations: int
    replans: int
    proactive_cpu_median_s: float
    failed: tuple[str, ...]


def _reserve(job: Job) -> float:
    reserve = job.params_as(CompetenceParams).reserve
    if reserve is None:
        raise ValueError(f"job {job.case_id}: a reserve job without a reserve")
    return reserve


def _case(job: Job, row: RunRow) -> ReserveCase:
    stats = row.stats if isinstance(row.stats, CompetenceStats) else None
    return ReserveCase(
        group=job.domain + (f" {job.variant}" if job.variant else ""),
        reserve=_reserve(job),
        case=job.case_id.split("@", 1)[0],
        success=row.outcome is RowOutcome.SUCCESS,
        stability=row.stability,
        reconfigurations=row.reconfigurations or 0,
        replans=row.replans or 0,
        proactive_cpu_s=0.0 if stats is None else stats.proactive.cpu_s,
    )


def summarise(jobs: Sequence[Job], rows: Mapping[tuple[str, str], RunRow]) -> list[ReserveLine]:
    """One entry per (domain, reserve), in job order, from the stored rows by (case id, config)."""
    table: dict[tuple[str, float], list[ReserveCase]] = defaultdict(list)
    for job in jobs:
        if job.key in rows:
            case = _case(job, rows[job.key])
            table[(case.group, case.reserve)].append(case)
    summary = []
    for (group, reserve), rs in table.items():
        ok = [r for r in rs if r.success]
        summary.append(
            ReserveLine(
                group=group,
                reserve=reserve,
                solved=len(ok),
                cases=len(rs),
                stability=statistics.fmean(r.stability or 0.0 for r in ok) if ok else None,
                reconfigurations=sum(r.reconfigurations for r in rs),
                replans=sum(r.replans for r in rs),
                proactive_cpu_median_s=statistics.median(r.proactive_cpu_s for r in rs),
                failed=tuple(sorted(r.case for r in rs if not r.success)),
            )
        )
    return summary
