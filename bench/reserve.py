"""Benchmark: FLEX-RR on the §7.2 suite with the reserve at several sizes (0 is the thesis' reactive FLEX-RR).

Every §7.2 case (``flexrr.experiment.cases.competence_cases``: ZenoTravel
81, DriverLog 60, Rover 45 medium + 36 hard) is supervised under FLEX-RR
with the campaign's noise, seeds and budgets (the thesis' × ``--budget-scale``),
once per reserve in ``--reserves`` (standard deviations of the model error
observed so far; ``flexrr.supervise.deviation``), in ``--workers`` processes.
Per domain and reserve it prints competence, mean stability of the
successes, reconfigurations (impasse and proactive), replans, the median
proactive CPU per run, and the failing cases.

Usage::

    .venv/bin/python bench/reserve.py                      # reserves 0, 3 (the default) and 4
    .venv/bin/python bench/reserve.py --reserves 0 3 --domains zenotravel --json

Target: with the default reserve FLEX-RR repairs every case (exit 1 otherwise).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections import defaultdict
from dataclasses import replace
from multiprocessing import Pool
from typing import Any

from flexrr.experiment.cases import COMPETENCE_DOMAINS, Job, Selection, jobs_for
from flexrr.experiment.jobs import competence_job
from flexrr.supervise.loop import RESERVE


def run(job: Job) -> dict[str, Any]:
    row = competence_job(job)
    return {
        "group": job.domain + (f" {job.variant}" if job.variant else ""),
        "reserve": job.params["reserve"],
        "case": job.case_id,
        "success": row["outcome"] == "success",
        "stability": row["stability"],
        "reconfigurations": row["reconfigurations"],
        "replans": row["replans"],
        "proactive_cpu_s": row["stats"]["proactive"]["cpu_s"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--reserves", type=float, nargs="+", default=[0.0, RESERVE, 4.0])
    parser.add_argument("--domains", nargs="+", choices=COMPETENCE_DOMAINS, default=list(COMPETENCE_DOMAINS))
    parser.add_argument("--budget-scale", type=float, default=0.1)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    base = [
        j
        for j in jobs_for(
            "competence", Selection(domains=tuple(args.domains), budget_scale=args.budget_scale)
        )
        if j.config == "flex-rr"
    ]
    jobs = [replace(j, params={**j.params, "reserve": r}) for r in args.reserves for j in base]
    with Pool(args.workers) as pool:
        rows = pool.map(run, jobs, chunksize=1)
    table: dict[tuple[str, float], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        table[(row["group"], row["reserve"])].append(row)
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
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        for s in summary:
            stab = "-" if s["stability"] is None else f"{s['stability']:.3f}"
            print(
                f"{s['group']:<13} reserve {s['reserve']:g}: {s['solved']}/{s['cases']} solved, stability {stab}, "
                f"{s['reconfigurations']} reconfigurations, {s['replans']} replans, proactive CPU/run "
                f"{1000 * s['proactive_cpu_median_s']:.1f} ms (median); failed: {', '.join(s['failed']) or '-'}"
            )
    default = [s for s in summary if s["reserve"] == RESERVE]
    if default:
        solved = sum(s["solved"] for s in default)
        cases = sum(s["cases"] for s in default)
        verdict = "PASS" if solved == cases else "FAIL"
        print(f"{verdict}: with the default reserve ({RESERVE:g}) FLEX-RR repairs {solved}/{cases} cases")
        return 0 if solved == cases else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
