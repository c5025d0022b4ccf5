"""§8.5 of the thesis: kernel replanning vs replanning from scratch on ZenoTravel, normal and hard domain.

The 7 hardest IPC-2002 numeric ZenoTravel problems (p14-p20) × 5 fuel-noise levels (every flight burns
level × U(0.5, 1.5) more fuel than modelled), in the IPC domain and in the hard one (refuel only at a
station), repaired at the first step the kernels say is not valid three ways: ``kernel`` (the thesis),
``kernel+`` (later kernels, dead ends dropped by one relaxed exploration, raced against scratch with a
10 % CPU share, shortened by the kernels; what the supervisor uses) and ``scratch``. The campaign is
:mod:`flexrr.experiment.kernel_bench`: every repair in its own worker process under a hard limit, rows in
a SQLite store (``--db`` resumes). Targets (PASS/FAIL lines): kernel+ CPU <= scratch CPU + 10 % on every
case, and kernel+ faster than scratch on every case where some kernel is reachable.

    python bench/kernel_replanning.py --smoke                  # p14-p15 at two levels, a few minutes
    python bench/kernel_replanning.py --domains hard --problems 18 19 20
    python bench/kernel_replanning.py --db /tmp/kernel.sqlite  # all 70 cases (~25 min)
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from flexrr.experiment import kernel_bench as kb
from flexrr.experiment.campaign import run_campaign
from flexrr.experiment.cases import KERNEL_LEVELS, KERNEL_PROBLEMS, KERNEL_VARIANTS, Selection
from flexrr.experiment.row import RunRow
from flexrr.experiment.runner import LocalRunner
from flexrr.experiment.store import Store


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add = parser.add_argument
    add("--smoke", action="store_true", help="p14 and p15 at noise 0.25 and 1.0")
    add("--domains", nargs="+", choices=KERNEL_VARIANTS, default=list(KERNEL_VARIANTS))
    add("--problems", nargs="+", type=int, default=list(KERNEL_PROBLEMS), metavar="N")
    add("--levels", nargs="+", type=float, default=list(KERNEL_LEVELS), metavar="L")
    add("--benchmarks", help="a folder with zenotravel-numeric/ (default: the problems shipped with flexrr)")
    add("--workers", type=int, default=1, help="jobs in parallel (default 1: parallel jobs affect times)")
    add("--db", type=Path, help="SQLite store of the rows (default: a temporary file); resumes a run")
    add("--json", type=Path, metavar="FILE", help="also write the rows and the verdicts as JSON")
    args = parser.parse_args(argv)
    if any(p not in KERNEL_PROBLEMS for p in args.problems):
        parser.error(f"--problems: §8.5's problems are {KERNEL_PROBLEMS[0]}-{KERNEL_PROBLEMS[-1]}")
    if args.benchmarks and not (Path(args.benchmarks) / "zenotravel-numeric").is_dir():
        parser.error(f"--benchmarks: no zenotravel-numeric/ under {args.benchmarks}")
    problems, levels = ((14, 15), (0.25, 1.0)) if args.smoke else (tuple(args.problems), tuple(args.levels))
    choice = kb.Choice(tuple(args.domains), problems, levels, args.benchmarks, args.smoke)
    jobs = kb.kernel_bench_jobs(choice)
    t0 = time.perf_counter()

    def progress(row: RunRow, done: int, total: int) -> None:
        print(
            f"  {done}/{total} {row.case_id} {row.config}: {row.outcome.value} {row.cpu_s or 0:.2f} s CPU"
            f" ({time.perf_counter() - t0:.0f} s)",
            file=sys.stderr,
            flush=True,
        )

    with tempfile.TemporaryDirectory() as tmp, Store(args.db or Path(tmp) / "kernel.sqlite") as store:
        runner = LocalRunner(max(1, args.workers))
        run_campaign(
            kb.CAMPAIGN, Selection(smoke=args.smoke), store, runner, " ".join(sys.argv), progress, jobs=jobs
        )
        stored = {r.key: r for r in store.runs(kb.CAMPAIGN, args.smoke)}
    rows = [stored[j.key] for j in jobs if j.key in stored]
    verdicts = kb.report(kb.cases_of(rows), sys.stdout)
    print()
    for v in verdicts:
        print(v)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"\nwall time {time.perf_counter() - t0:.1f} s, {args.workers} worker(s), load average now {load:.2f}"
    )
    if args.json:
        args.json.write_text(
            json.dumps({"verdicts": verdicts, "rows": [r.as_json() for r in rows]}, indent=1)
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
