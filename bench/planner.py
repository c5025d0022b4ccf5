"""Benchmark: flexrr's built-in numeric planner vs ENHSP, side by side, same problems, same budget.

The campaign (problems, planners, jobs, summary) is :mod:`flexrr.experiment.planner_bench`; rows go to
a SQLite store (``--db``; a run on the same file resumes). Usage::

    .venv/bin/python bench/planner.py --smoke                       # a few small problems, < 2 min
    .venv/bin/python bench/planner.py --domains ipc --out /tmp/ipc.json --db /tmp/planner.sqlite
    .venv/bin/python bench/planner.py --domains rovers-numeric --problems p01-p10 --budget 30
    .venv/bin/python bench/planner.py --planners builtin,enhsp,enhsp-ha --json
    .venv/bin/python bench/planner.py --domains ipc2023 --dataset ../ipc2023-dataset \
        --planners builtin,enhsp,enhsp-sat-hadd,enhsp-sat-hmrph --workers 1 --markdown /tmp/ipc2023.md
    .venv/bin/python bench/planner.py ... --db store.sqlite --rerun builtin    # the built-in rows again

The IPC-2023 numeric dataset is not shipped: ``git clone https://github.com/ipc2023-numeric/ipc2023-dataset``
and pass the checkout as ``--dataset``. ``--domains ipc2023`` runs its PDDL 2.1 level-2 domains (no durative
actions, processes or events) and the three copies in ../shared/benchmarks ({counters,farmland,sailing}-ipc2023,
reported with the dataset's runs when the files are the same); ``ipc2023:NAME`` one dataset domain.
With two or more ENHSP configurations the report has their per-problem best (``enhsp-best``). The script exits
1 when a target of the run is missed (IPC-2002 coverage, generated problems, IPC-2023 per domain and in total,
invalid plans), 0 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from flexrr.experiment import planner_bench as pb
from flexrr.experiment import planner_report as report
from flexrr.experiment.runner import LocalRunner
from flexrr.experiment.store import Store

DEFAULT_BENCHMARKS = Path(__file__).resolve().parents[2] / "shared" / "benchmarks"
SETS = ", ".join([*pb.IPC_DOMAINS, *pb.IPC2023_SHARED, *pb.GEN_SETS])
OPTIONS: tuple[tuple[str, dict[str, object]], ...] = (
    (
        "--domains",
        {
            "nargs": "+",
            "metavar": "NAME",
            "help": f"problem sets: {SETS}, or 'ipc' / 'generated' / 'ipc2023' (needs --dataset) / 'ipc2023:NAME'",
        },
    ),
    ("--dataset", {"type": Path, "help": f"IPC-2023 numeric dataset checkout ({pb.IPC2023_HOWTO})"}),
    ("--problems", {"default": "p01-p20", "help": "IPC problem numbers, e.g. p01-p10 or 1,5,20"}),
    ("--budget", {"type": float, "help": "seconds per IPC problem and planner (default 60; smoke 5)"}),
    ("--gen-budget", {"type": float, "help": "seconds per generated problem (default 10; smoke 5)"}),
    ("--gen-seeds", {"type": int, "default": 3, "help": "generated problems per size (seeds 0..N-1)"}),
    ("--workers", {"type": int, "default": 2, "help": "runs in parallel (parallel runs affect times)"}),
    ("--grace", {"type": float, "default": 5.0, "help": "seconds after the budget before a hard kill"}),
    ("--planners", {"default": "builtin,enhsp", "help": f"comma-separated, from {', '.join(pb.PLANNERS)}"}),
    (
        "--smoke",
        {"action": "store_true", "help": "a handful of small problems (IPC p01-p02, smallest generated)"},
    ),
    ("--keep-either", {"action": "store_true", "help": "do not rewrite (either ...) types"}),
    ("--benchmarks", {"type": Path, "default": DEFAULT_BENCHMARKS, "help": "benchmark root"}),
    ("--json", {"action": "store_true", "help": "print the results as JSON on stdout instead of tables"}),
    ("--out", {"type": Path, "help": "also write the results as JSON to this file"}),
    (
        "--markdown",
        {"type": Path, "help": "also write the per-domain coverage table as markdown to this file"},
    ),
    ("--db", {"type": Path, "help": "SQLite store of the runs (default: a temporary file); resumes"}),
    (
        "--rerun",
        {
            "default": "",
            "metavar": "PLANNERS",
            "help": "comma-separated planners whose stored rows of the selected problems are dropped and run "
            "again (after a change to that planner; the others' rows are kept)",
        },
    ),
    ("--quiet", {"action": "store_true", "help": "no progress lines on stderr"}),
)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench/planner.py", description=__doc__.splitlines()[0])
    for flag, kwargs in OPTIONS:
        parser.add_argument(flag, **kwargs)  # type: ignore[arg-type]
    args = parser.parse_args(argv)
    budget = args.budget if args.budget is not None else (5.0 if args.smoke else 60.0)
    gen_budget = args.gen_budget if args.gen_budget is not None else (5.0 if args.smoke else 10.0)
    try:
        planners, notes = pb.available([p.strip() for p in args.planners.split(",") if p.strip()])
        names, dataset = pb.dataset_selection(args.domains or ["ipc", "generated"])
        ipc, gen = pb.problem_sets(names)
        numbers = [1, 2] if args.smoke else pb.parse_problems(args.problems)
        cases = _dataset_cases(args.dataset, dataset, numbers, budget, notes)
        cases = pb.mark_duplicates(
            cases + pb.ipc_cases(args.benchmarks, ipc, numbers, budget, args.keep_either)
        )
    except ValueError as exc:
        parser.error(str(exc))
    if not planners:
        parser.error("no planner left to run")
    rerun = [p.strip() for p in args.rerun.split(",") if p.strip()]
    if [p for p in rerun if p not in planners]:
        parser.error(
            f"--rerun names a planner this run does not run: {', '.join(p for p in rerun if p not in planners)}"
        )
    generated, why = pb.generated_cases(gen, args.gen_seeds, gen_budget, args.smoke)
    if why:
        print(f"bench/planner.py: {why}", file=sys.stderr)
    cases += generated
    if not cases:
        print("bench/planner.py: no problems selected", file=sys.stderr)
        return 2
    if not args.quiet:
        print(
            f"bench/planner.py: {len(cases)} problems x {len(planners)} planners, {args.workers} worker(s)",
            file=sys.stderr,
        )
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp, Store(args.db or Path(tmp) / "planner.sqlite") as store:
        progress = None if args.quiet else pb.progress_line(cases)
        fresh = [c for c in cases if not c.meta.same_as]
        forgotten = store.forget(pb.CAMPAIGN, args.smoke, [(pb.case_id(c), p) for c in fresh for p in rerun])
        if forgotten and not args.quiet:
            print(
                f"bench/planner.py: {forgotten} stored row(s) of {', '.join(rerun)} to run again",
                file=sys.stderr,
            )
        runs = pb.run_planners(
            fresh, planners, args.grace, store, LocalRunner(max(1, args.workers)), args.smoke, progress
        )
    runs = pb.with_duplicates(runs, cases)
    wall = time.perf_counter() - t0
    notes += [why] if why else []
    cases, left_out = pb.complete(cases, runs, planners)
    if left_out:
        notes.append(
            f"{len(left_out)} problem(s) left out, a planner's row missing (another run holds it, or it was"
            f" removed; the same command runs it): {', '.join(left_out[:5])}{' ...' if len(left_out) > 5 else ''}"
        )
    meta = report.meta(planners, cases, notes, args.workers, (budget, gen_budget, args.grace), wall)
    result = report.result_doc(runs, cases, planners, meta)
    if args.out:
        args.out.write_text(json.dumps(result, indent=1))
    if args.json:
        json.dump(result, sys.stdout, indent=1)
        print()
    summary = report.summarise(runs, cases, planners)
    if not args.json:
        report.print_report(runs, cases, planners, summary, meta)
    if args.markdown:
        args.markdown.write_text(report.markdown_table(summary, planners))
    return 1 if result["targets_missed"] else 0


def _dataset_cases(
    root: Path | None, names: tuple[str, ...] | None, numbers: list[int], budget: float, notes: list[str]
) -> list[pb.Case]:
    """The IPC-2023 dataset's cases (none when it is not selected); its left-out domains go to ``notes``."""
    if names is None:
        return []
    if root is None:
        raise ValueError(f"--domains ipc2023 needs --dataset DIR ({pb.IPC2023_HOWTO})")
    domains = pb.dataset_domains(root)
    notes += [f"IPC-2023 {d.name} left out: {d.excluded}" for d in domains if d.excluded]
    kept = [d.name for d in domains if not d.excluded]
    notes.append(f"IPC-2023 dataset {root}: {len(kept)} level-2 domain(s): {', '.join(kept)}")
    return pb.dataset_cases(domains, names, numbers, budget)


if __name__ == "__main__":
    sys.exit(main())
