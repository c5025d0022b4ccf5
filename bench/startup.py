"""Start-up of the ``flexrr`` command against bare Python, measured in the same run (issue #13).

    .venv/bin/python bench/startup.py [--runs 15] [--json]

Runs ``python -c pass``, ``flexrr --version`` and ``flexrr validate rover fig6-2 fig6-2`` in turn
(round-robin, so that a drift of the machine's speed touches all three alike) and prints each one's
median wall time and how much it is above bare Python. Targets: ``--version`` ≤ 0.15 s above,
``validate`` ≤ 0.35 s above. Exit 1 when a target is missed.

On a loaded machine the wall time is mostly waiting for a core, so each command's median CPU time
(user + system) is printed too, with the load average: the figure that load hardly changes.
The package's sources are byte-compiled first (``compileall``, as ``pip install`` does), so that
a checkout run with ``PYTHONDONTWRITEBYTECODE`` is not timed compiling itself.
"""

from __future__ import annotations

import argparse
import compileall
import importlib.util
import json
import os
import resource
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


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(command: list[str]) -> tuple[float, float]:
    """The wall and CPU seconds of one run of ``command``."""
    cpu0, t0 = _children_cpu(), time.perf_counter()
    subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - t0, _children_cpu() - cpu0


def compile_package() -> None:
    """Byte-compile the ``flexrr`` package the commands import (a no-op where it is already compiled)."""
    spec = importlib.util.find_spec("flexrr")
    if spec is not None and spec.submodule_search_locations:
        for folder in spec.submodule_search_locations:
            compileall.compile_dir(folder, quiet=1)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15, help="timed runs of each command (default 15)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    compile_package()
    for command in COMMANDS.values():  # warm the file cache and the grammar cache
        timed(command)
    walls: dict[str, list[float]] = {name: [] for name in COMMANDS}
    cpus: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for _ in range(args.runs):
        for name, command in COMMANDS.items():
            w, c = timed(command)
            walls[name].append(w)
            cpus[name].append(c)
    median = {name: statistics.median(ts) for name, ts in walls.items()}
    cpu = {name: statistics.median(ts) for name, ts in cpus.items()}
    base = median["python -c pass"]
    above = {name: median[name] - base for name in TARGETS}
    cpu_above = {name: cpu[name] - cpu["python -c pass"] for name in TARGETS}
    met = {name: above[name] <= limit for name, limit in TARGETS.items()}
    load = os.getloadavg()[0]
    if args.json:
        doc = {
            "median_s": median,
            "above_python_s": above,
            "median_cpu_s": cpu,
            "cpu_above_python_s": cpu_above,
            "load_average_1min": load,
            "cores": os.cpu_count(),
            "targets_s": TARGETS,
            "met": met,
        }
        print(json.dumps(doc, indent=2))
    else:
        print(f"load average {load:.2f} on {os.cpu_count()} cores")
        print(f"{'command':40} {'median':>8} {'above python':>13} {'target':>7}      {'CPU':>7} {'above':>7}")
        for name, m in median.items():
            extra = (
                f"{'':28}"
                if name not in TARGETS
                else (f"{above[name]:+12.3f}s {TARGETS[name]:6.2f}s {'ok    ' if met[name] else 'MISSED'}")
            )
            cpu_extra = f" {cpu_above[name]:+7.3f}s" if name in TARGETS else ""
            print(f"{name:40} {m:7.3f}s {extra} {cpu[name]:7.3f}s{cpu_extra}")
    return 0 if all(met.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
