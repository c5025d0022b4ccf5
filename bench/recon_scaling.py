"""§7.3 (and, with --optimise, §7.4) of the thesis: how ReCon scales with the length of the DMAP.

The suites are App. B's: 405 Planetary Rover cases (plans of 1-50 actions)
and 225 DriverLog cases (1-75), from ``flexrr.generate.scaling_suite``; with
--extended, plans of about 100, 150 and 200 actions (``extended_suite``).
Each case's plan is partially valid at step 0, so ReCon solves a DMAP over
the whole plan. A case is answered when ReCon gives a reconfiguration (the
fewest changes, proven) or a proof that none exists within the budget (60 s
as in the thesis); with --optimise the reconfiguration must also be proven
optimal (Rover: minimise ``(comm_cost)``; DriverLog: ``(fuel-used)``), §7.4.

A case's time: compiling the plan's DMAP model, solving, re-checking, in a
worker whose backend was warmed up first (:mod:`flexrr.experiment.scaling_bench`;
rows in a SQLite store, ``--db`` resumes), in the thesis' six buckets per
length class beside the thesis' figures, with the CPU time too.

    python bench/recon_scaling.py --smoke              # ~20 cases per domain, seconds
    python bench/recon_scaling.py --backends auto,search,milp,smt
    python bench/recon_scaling.py --extended           # ~100-200 actions (target: each <= 5 s)
    python bench/recon_scaling.py --optimise           # §7.4 (same as bench/recon_optimise.py)

Targets (PASS/FAIL lines on wall-clock time, with the CPU-time verdict beside):
§7.3 — every case answered, >= 95 % within 100 ms, none above 1 s;
--extended — every case answered within 5 s; --optimise — optimality proven
for every case of up to 50 actions within 10 s.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

from flexrr.experiment import scaling_bench as sb
from flexrr.experiment.campaign import run_campaign
from flexrr.experiment.cases import Selection
from flexrr.experiment.runner import LocalRunner
from flexrr.experiment.store import Store
from flexrr.recon.backends import DEFAULT_BACKEND


def main(argv: list[str] | None = None, optimise_default: bool = False) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add = parser.add_argument
    add("--smoke", action="store_true", help="a small subset of each suite")
    add("--extended", action="store_true", help="the ~100-200-action suite instead")
    add("--optimise", action="store_true", default=optimise_default, help="§7.4: prove the optimum")
    add("--backends", default=DEFAULT_BACKEND, help="comma-separated: auto, search, milp, smt, portfolio")
    add("--domains", default="rover,driverlog", help="comma-separated (default rover,driverlog)")
    add("--timeout", type=float, default=60.0, help="budget per case in seconds (default 60)")
    add("--json", metavar="FILE", help="write every row and the summary as JSON")
    add("--db", type=Path, help="SQLite store of the rows (default: a temporary file); resumes a run")
    add("--workers", type=int, default=1, help="cases in parallel (default 1: parallel cases affect times)")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    domains, backends = tuple(args.domains.split(",")), tuple(args.backends.split(","))
    jobs = sb.scaling_bench_jobs(
        sb.Choice(domains, backends, args.timeout, args.optimise, args.extended, args.smoke)
    )

    def progress(row: dict[str, object], done: int, total: int) -> None:
        if done % 50 == 0:
            print(f"  {done}/{total} cases, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)

    with tempfile.TemporaryDirectory() as tmp, Store(args.db or Path(tmp) / "scaling.sqlite") as store:
        runner = LocalRunner(max(1, args.workers))
        command = " ".join(sys.argv)
        run_campaign(sb.CAMPAIGN, Selection(smoke=args.smoke), store, runner, command, progress, jobs=jobs)
        stored = {r.key: r for r in store.runs(sb.CAMPAIGN, args.smoke)}
    rows = [sb.row_of(stored[j.key]) for j in jobs if j.key in stored]
    summary, verdicts = sb.report(rows, args.optimise, args.extended, sys.stdout)
    print("", file=sys.stdout)
    for v in verdicts:
        print(v, file=sys.stdout)
    print(
        f"\nwall time {time.perf_counter() - t0:.1f} s (cases are generated and grounded outside the timings)"
    )
    if args.json:
        doc = {
            "summary": {k: asdict(v) for k, v in summary.items()},
            "verdicts": verdicts,
            "rows": [asdict(r) for r in rows],
        }
        Path(args.json).write_text(json.dumps(doc, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
