"""Fuzz the ``flexrr`` command line: N mutated inputs through the in-process entry point.

Classes of input (drawn evenly): mutated domains, problems and plans (text
edits), states and event scripts (JSON edits: NaN, ±Infinity, huge integers,
1e308, unknown names, wrong types), noise specifications and numeric flags
(``--alpha``, ``--tolerance``, ``--reserve``, ``--tightness``) from a grammar
of right and wrong parts; see ``tests/fuzzing.py``. The property: exit 0/1
with a well-formed answer (strict JSON under ``--json``) or exit 2 with one
line (and a JSON error object under ``--json``), never a traceback, a hang
(30 s per case) or another exit code; domains and problems that load
round-trip through the writers, flatten and compact.

    .venv/bin/python bench/fuzz.py --count 10000 --seed 1
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from fuzzing import Case, describe, main_loop


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--count", type=int, default=10_000, help="mutated inputs (default 10000)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the mutations (default 1)")
    args = parser.parse_args()
    failures: list[tuple[Case, str]] = []

    def report(case: Case, wrong: str) -> None:
        failures.append((case, wrong))
        print(f"FAIL {wrong}\n     {describe(case)}", flush=True)

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        per_class = main_loop(args.count, args.seed, Path(tmp), report)
    wall = time.perf_counter() - t0
    classes = ", ".join(f"{k} {v}" for k, v in per_class.items())
    print(f"{sum(per_class.values())} mutated inputs (seed {args.seed}; {classes}) in {wall:.0f} s")
    print(f"{len(failures)} broke the property" if failures else "every answer had the property")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
