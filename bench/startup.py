"""Start-up of the ``flexrr`` command against bare Python, measured in the same run (issue #13).

    .venv/bin/python bench/startup.py [--runs 15] [--json]

Runs ``python -c pass``, ``flexrr --version`` and ``flexrr validate rover fig6-2 fig6-2`` in turn
(round-robin, so that a drift of the machine's speed touches all three alike) and prints each one's
median wall time and how much it is above bare Python. Targets: ``--version`` ≤ 0.15 s above,
``validate`` ≤ 0.35 s above. Exit 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

FLEXRR = str(Path(sys.executable).with_name("flexrr"))
COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "flexrr --version": [FLEXRR, "--version"],
    "flexrr validate rover fig6-2 fig6-2": [FLEXRR, "validate", "rover", "fig6-2", "fig6-2"],
}
TARGETS = {"flexrr --version": 0.15, "flexrr validate rover fig6-2 fig6-2": 0.35}


def wall(command: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - t0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15, help="timed runs of each command (default 15)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    for command in COMMANDS.values():  # warm the file cache and the grammar cache
        wall(command)
    times: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for _ in range(args.runs):
        for name, command in COMMANDS.items():
            times[name].append(wall(command))
    median = {name: statistics.median(ts) for name, ts in times.items()}
    base = median["python -c pass"]
    above = {name: median[name] - base for name in TARGETS}
    met = {name: above[name] <= limit for name, limit in TARGETS.items()}
    if args.json:
        doc = {"median_s": median, "above_python_s": above, "targets_s": TARGETS, "met": met}
        print(json.dumps(doc, indent=2))
    else:
        print(f"{'command':40} {'median':>8} {'above python':>13} {'target':>7}")
        for name, m in median.items():
            extra = ""
            if name in TARGETS:
                extra = f"{above[name]:+12.3f}s {TARGETS[name]:6.2f}s {'ok' if met[name] else 'MISSED'}"
            print(f"{name:40} {m:7.3f}s {extra}")
    return 0 if all(met.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
