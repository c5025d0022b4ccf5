"""Benchmark: the time to write the run report of a long run (acceptance: ≤ 1 s for 200 steps).

A generated problem with a plan of at least ``--steps`` steps (zenotravel,
App. B, goals at ``--tightness`` so the noisy run meets impasses) is
supervised under FLEX-RR with Gaussian noise on time and fuel and the
default reserve; its event log is kept in memory. Then
``flexrr.report.write_report`` is timed ``--repeat`` times (the median
counts), against two baselines measured in the same run: the supervised run
itself, and writing the same events as JSON lines (what ``--log`` costs).

Usage::

    .venv/bin/python bench/report_speed.py            # 200 steps
    .venv/bin/python bench/report_speed.py --json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from flexrr.experiment.cases import load_generated
from flexrr.generate import generate
from flexrr.report import write_report
from flexrr.supervise.environment import SimulatedEnvironment
from flexrr.supervise.log import EventLog
from flexrr.supervise.loop import Config, supervise
from flexrr.supervise.noise import parse_noise

NOISE = "time-spent:gauss:0.05,total-fuel-used:gauss:0.05"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200, help="at least this many plan steps (default 200)")
    ap.add_argument(
        "--tightness", type=float, default=0.9, help="goal tightness of the generator (default 0.9)"
    )
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    size = 10
    while True:
        g = generate("zenotravel", size=size, seed=args.seed, tightness=args.tightness)
        if g.plan_length >= args.steps:
            break
        size += 1
    task, plan = load_generated(g)
    log = EventLog()
    t0 = time.perf_counter()
    summary = supervise(
        task,
        plan,
        SimulatedEnvironment(task, parse_noise(NOISE), seed=args.seed),
        Config(recon_budget_s=10.0),
        log,
    )
    run_s = time.perf_counter() - t0
    out = Path(tempfile.mkdtemp(prefix="flexrr-report-")) / "report.html"
    times, log_times = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        write_report(log.events, out)
        times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        out.with_suffix(".jsonl").write_text(
            "".join(json.dumps(e, sort_keys=True) + "\n" for e in log.events)
        )
        log_times.append(time.perf_counter() - t0)
    report_s, log_s = statistics.median(times), statistics.median(log_times)
    doc = {
        "problem": g.name,
        "plan_steps": len(plan),
        "steps_executed": summary.steps,
        "outcome": summary.outcome,
        "repairs": summary.reconfigurations + summary.replans,
        "events": len(log.events),
        "report_bytes": out.stat().st_size,
        "report_s": report_s,
        "run_s": run_s,
        "report_over_run": report_s / run_s,
        "report_over_jsonl": report_s / log_s,
    }
    if args.json:
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    else:
        print(
            f"{g.name}: {len(plan)} plan steps, {summary.steps} executed ({summary.outcome}, "
            f"{doc['repairs']} repairs, {len(log.events)} events)\n"
            f"report written in {report_s:.3f} s (median of {args.repeat}; {doc['report_bytes'] / 1e3:.0f} kB), "
            f"{doc['report_over_run']:.3f}× the supervised run ({run_s:.2f} s), "
            f"{doc['report_over_jsonl']:.1f}× writing the JSON-lines log"
        )
    return 0 if report_s <= 1.0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
