"""``bench/reserve.py`` as a campaign: FLEX-RR on the §7.2 suite once per reserve size.

The jobs are the ``competence`` campaign's FLEX-RR jobs, one copy per
reserve (``params["reserve"]``, case ids ``<case>@<reserve>``), stored as
the campaign ``reserve``; :func:`summarise` gives, per domain and reserve,
competence, mean stability of the successes, reconfigurations, replans, the
median proactive CPU per run and the failing cases.
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

from flexrr.experiment.cases import Job, Selection, jobs_for

CAMPAIGN = "reserve"


def reserve_jobs(selection: Selection, reserves: Sequence[float]) -> list[Job]:
    """The FLEX-RR jobs of ``selection``'s §7.2 suite, once per reserve, reserve by reserve."""
    base = [j for j in jobs_for("competence", selection) if j.config == "flex-rr"]
    return [
        replace(j, campaign=CAMPAIGN, case_id=f"{j.case_id}@{r:g}", params={**j.params, "reserve": r})
        for r in reserves
        for j in base
    ]


def _case(job: Job, row: Mapping[str, Any]) -> dict[str, Any]:
    stats = row["stats"] or {}
    return {
        "group": job.domain + (f" {job.variant}" if job.variant else ""),
        "reserve": job.params["reserve"],
        "case": job.case_id.split("@", 1)[0],
        "success": row["outcome"] == "success",
        "stability": row["stability"],
        "reconfigurations": row["reconfigurations"] or 0,
        "replans": row["replans"] or 0,
        "proactive_cpu_s": float(stats.get("proactive", {}).get("cpu_s", 0.0)),
    }


def summarise(jobs: Sequence[Job], rows: Mapping[tuple[str, str], Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One entry per (domain, reserve), in job order, from the stored rows by (case id, config)."""
    table: dict[tuple[str, float], list[dict[str, Any]]] = defaultdict(list)
    for job in jobs:
        if job.key in rows:
            case = _case(job, rows[job.key])
            table[(case["group"], case["reserve"])].append(case)
    summary = []
    for (group, reserve), rs in table.items():
        ok = [r for r in rs if r["success"]]
        summary.append(
            {
                "group": group,
                "reserve": reserve,
                "solved": len(ok),
                "cases": len(rs),
                "stability": statistics.fmean(r["stability"] for r in ok) if ok else None,
                "reconfigurations": sum(r["reconfigurations"] for r in rs),
                "replans": sum(r["replans"] for r in rs),
                "proactive_cpu_median_s": statistics.median(r["proactive_cpu_s"] for r in rs),
                "failed": sorted(r["case"] for r in rs if not r["success"]),
            }
        )
    return summary
