"""Benchmark: FLEX-RR on the §7.2 suite with the reserve at several sizes (0 is the thesis' reactive FLEX-RR).

Every §7.2 case (``flexrr.experiment.cases.competence_cases``: ZenoTravel
81, DriverLog 60, Rover 45 medium + 36 hard) is supervised under FLEX-RR
with the campaign's noise, seeds and budgets (the thesis' × ``--budget-scale``),
once per reserve in ``--reserves`` (standard deviations of the model error
observed so far; ``flexrr.supervise.deviation``), as the campaign ``reserve``
in ``--workers`` worker processes (rows in a SQLite store: ``--db`` resumes).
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
import sys
import tempfile
from dataclasses import asdict
from pathlib import Path

from flexrr.experiment import reserve_bench
from flexrr.experiment.campaign import run_campaign
from flexrr.experiment.cases import COMPETENCE_DOMAINS, Selection
from flexrr.experiment.runner import LocalRunner
from flexrr.experiment.store import Store
from flexrr.supervise.loop import RESERVE


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--reserves", type=float, nargs="+", default=[0.0, RESERVE, 4.0])
    parser.add_argument("--domains", nargs="+", choices=COMPETENCE_DOMAINS, default=list(COMPETENCE_DOMAINS))
    parser.add_argument("--budget-scale", type=float, default=0.1)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    parser.add_argument(
        "--db", type=Path, help="SQLite store of the runs (default: a temporary file); resumes"
    )
    args = parser.parse_args(argv)
    selection = Selection(domains=tuple(args.domains), budget_scale=args.budget_scale)
    jobs = reserve_bench.reserve_jobs(selection, args.reserves)
    with tempfile.TemporaryDirectory() as tmp, Store(args.db or Path(tmp) / "reserve.sqlite") as store:
        command = " ".join(sys.argv)
        run_campaign(reserve_bench.CAMPAIGN, selection, store, LocalRunner(args.workers), command, jobs=jobs)
        stored = {r.key: r for r in store.runs(reserve_bench.CAMPAIGN, False)}
    summary = reserve_bench.summarise(jobs, stored)
    if args.json:
        json.dump([asdict(s) for s in summary], sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        for s in summary:
            stab = "-" if s.stability is None else f"{s.stability:.3f}"
            print(
                f"{s.group:<13} reserve {s.reserve:g}: {s.solved}/{s.cases} solved, stability {stab}, "
                f"{s.reconfigurations} reconfigurations, {s.replans} replans, proactive CPU/run "
                f"{1000 * s.proactive_cpu_median_s:.1f} ms (median); failed: {', '.join(s.failed) or '-'}"
            )
    default = [s for s in summary if s.reserve == RESERVE]
    if default:
        solved = sum(s.solved for s in default)
        cases = sum(s.cases for s in default)
        verdict = "PASS" if solved == cases else "FAIL"
        print(f"{verdict}: with the default reserve ({RESERVE:g}) FLEX-RR repairs {solved}/{cases} cases")
        return 0 if solved == cases else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
