"""Benchmark: do time budgets hold end to end? ``flexrr plan`` / ``flexrr reconfigure`` and the library calls.

For every case and budget T ∈ {0.2, 1, 3} s (``--budgets``):

* ``flexrr plan CASE --timeout T`` and ``flexrr reconfigure CASE PLAN --timeout T --backend B`` for
  every backend, each a fresh process: the wall time must be at most ``1.1 T + start-up``, where
  start-up is the wall time of the same command's ``--help`` (``flexrr plan --help``, ``flexrr
  reconfigure --help``: the interpreter, the command's modules, its parser) run just before it —
  ``flexrr --version`` answers before any command module is imported, and is printed for reference. Each row runs ``--repeats`` (default 3) such pairs and the
  pair with the least ``wall − start-up`` counts: on a shared machine start-up alone varies by
  a second from one run to the next, and adjacent runs see the same load;
* the library calls :func:`flexrr.plan.planner.plan` and :func:`flexrr.recon.reconfigure.reconfigure`
  on a task already loaded (the planner's compiled view dropped first, so that the call pays for it;
  z3 and HiGHS imported before, their import being the library's start-up): at most ``1.1 T + 50 ms``.

Cases: the IPC-2002 driverlog-hard p20 and rovers p20 (``../shared/benchmarks``; skipped with a
message when absent) and the generated rover and driverlog problems of size 40 (``flexrr generate``,
seed 1) on the shipped domains. ReCon needs a plan: the generated ones come with theirs (partially
valid by design, reconfigured at step 0); driverlog-hard p20 gets the greedy plan of
``bench/ipc_plans.py``; rovers p20 has none (the built-in planner finds none in 120 s), so ReCon is
given the empty plan, which it answers ``invalid`` — what is measured there is that loading and
grounding are inside the budget.

Prints one table row per (case, command, T) with PASS/FAIL; exit 1 when a row fails.

    python bench/budgets.py                      # every row, ~4 min on two loaded cores
    python bench/budgets.py --budgets 0.2 --cases rover-n40
    python bench/budgets.py --budgets 0.2 --no-library --backends smt portfolio milp
    python bench/budgets.py --imports --repeats 10   # what importing z3, numpy, highspy costs here

``--imports`` checks the import costs :mod:`flexrr.recon.backends.solvers` assumes: a backend
imports its solver inside the budget only when the time left pays for it.
"""

from __future__ import annotations

import argparse
import gc
import json
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from flexrr import domains  # noqa: E402
from flexrr.generate import generate, write  # noqa: E402
from flexrr.loading import load  # noqa: E402
from flexrr.plan import planner as planner_module  # noqa: E402
from flexrr.recon.backends import BACKEND_NAMES  # noqa: E402
from flexrr.recon.reconfigure import reconfigure  # noqa: E402

SHARED = HERE.parents[1] / "shared" / "benchmarks"
BUDGETS = (0.2, 1.0, 3.0)
BACKENDS = BACKEND_NAMES
FACTOR, LIBRARY_SLACK_S = 1.1, 0.05


@dataclass(frozen=True)
class Case:
    name: str
    domain: str
    problem: str
    plan: str | None  # None: ReCon is not measured on this case


@dataclass(frozen=True)
class Row:
    case: str
    what: str
    budget: float
    wall: float
    bound: float
    answer: str
    startup: float = 0.0  # the start-up probe run beside it (0 for library calls)


def flexrr_command() -> list[str]:
    exe = Path(sys.executable).with_name("flexrr")
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "flexrr.cli.main"]


def cases(folder: Path, wanted: set[str] | None) -> list[Case]:
    out: list[Case] = []
    if SHARED.is_dir():
        from ipc_plans import make_plan

        for name in ("driverlog-hard-numeric", "rovers-numeric"):
            domain, problem = SHARED / name / "domain.pddl", SHARED / name / "p20.pddl"
            plan_path = folder / f"{name}-p20.plan"
            text = None
            if wanted is None or f"{name}-p20" in wanted:
                task = load(domain, problem).task
                text, _ = make_plan(name, task)
            plan_path.write_text(text or "", encoding="utf-8")
            out.append(Case(f"{name}-p20", str(domain), str(problem), str(plan_path)))
    else:
        print(f"skipping the IPC problems: {SHARED} is not present", file=sys.stderr)
    for domain in ("rover", "driverlog"):
        generated = generate(domain, 40, 1)
        problem, plan = write(generated, folder)
        out.append(Case(f"{domain}-n40", domains.resolve_domain(domain), str(problem), str(plan)))
    return [c for c in out if wanted is None or c.name in wanted]


def wall_of(argv: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    try:
        doc = json.loads(done.stdout)
        answer = str(doc.get("status") or doc.get("answer"))
    except json.JSONDecodeError:
        answer = f"exit {done.returncode}" + (f": {done.stderr.strip()[:60]}" if done.returncode else "")
    return wall, answer


def startup_probe(flexrr: list[str]) -> list[str]:
    has_version = subprocess.run([*flexrr, "--version"], capture_output=True).returncode == 0
    return [*flexrr, "--version" if has_version else "--help"]


def cli_rows(
    case: Case,
    budgets: tuple[float, ...],
    probe: list[str],
    startups: list[float],
    repeats: int,
    backends: tuple[str, ...] = BACKENDS,
) -> list[Row]:
    flexrr = probe[:-1]
    commands = [("plan", [*flexrr, "plan", case.domain, case.problem, "--quiet", "--json"])]
    if case.plan is not None:
        base = [*flexrr, "reconfigure", case.domain, case.problem, case.plan, "--json"]
        commands += [(f"reconfigure {b}", [*base, "--backend", b]) for b in backends]
    rows = []
    for what, argv in commands:
        # the command's own start-up: the interpreter, the command's modules and its parser (``--help``);
        # ``flexrr --version`` answers before any of them is imported, so it no longer measures that
        own_probe = [*flexrr, argv[len(flexrr)], "--help"]
        for t in budgets:
            pairs = []
            for _ in range(repeats):  # each run right after a start-up probe, under the same load
                startup = wall_of(own_probe)[0]
                startups.append(startup)
                wall, answer = wall_of([*argv, "--timeout", f"{t:g}"])
                pairs.append((wall - startup, wall, startup, answer))
            _, wall, startup, answer = min(pairs)  # the least disturbed pair counts
            rows.append(Row(case.name, f"cli {what}", t, wall, FACTOR * t, answer, startup))
    return rows


def library_rows(case: Case, budgets: tuple[float, ...], backends: tuple[str, ...] = BACKENDS) -> list[Row]:
    import highspy  # noqa: F401  (the solvers' imports are the library's start-up, paid once per process)
    import z3  # noqa: F401

    loaded = load(case.domain, case.problem, case.plan)
    task = loaded.task
    # a long-lived task, as in the CLI: without this a full collection of the heap (0.4 s on these
    # tasks) may land inside any call, a pause of Python's that no budget check can shorten
    gc.collect()
    gc.freeze()
    rows = []
    for t in budgets:
        planner_module._RELAXED.clear()  # the call pays for compiling its planning view
        gc.collect()
        t0 = time.perf_counter()
        result = planner_module.plan(task, timeout_s=t)
        wall = time.perf_counter() - t0
        rows.append(Row(case.name, "lib plan()", t, wall, FACTOR * t + LIBRARY_SLACK_S, result.status.value))
    if loaded.plan is None or case.plan is None:
        return rows
    for backend in backends:
        for t in budgets:
            gc.collect()
            t0 = time.perf_counter()
            answer = reconfigure(task, loaded.plan, 0, task.init, backend=backend, timeout_s=t)
            wall = time.perf_counter() - t0
            bound = FACTOR * t + LIBRARY_SLACK_S
            rows.append(Row(case.name, f"lib reconfigure() {backend}", t, wall, bound, answer.status.value))
    return rows


IMPORT_PROBE = """
import sys, time
import flexrr.cli.recon_cmd  # what a reconfigure command has imported when its backend first solves
took = []
for name in sys.argv[1:]:
    t0 = time.perf_counter()
    __import__(name)
    took.append(time.perf_counter() - t0)
print(" ".join(f"{t:.4f}" for t in took))
"""


def import_costs(repeats: int) -> int:
    """Print what importing each solver module costs in a fresh process, beside ``IMPORT_COST_S``."""
    from flexrr.recon.backends.solvers import IMPORT_COST_S

    names = list(IMPORT_COST_S)  # in import order: numpy before highspy, as the MILP backend imports them
    runs = []
    for _ in range(repeats):
        done = subprocess.run([sys.executable, "-c", IMPORT_PROBE, *names], capture_output=True, text=True)
        runs.append([float(v) for v in done.stdout.split()])
    print("| module | min (s) | median (s) | max (s) | IMPORT_COST_S (s) |")
    print("|---|---|---|---|---|")
    for k, name in enumerate(names):
        took = [run[k] for run in runs]
        print(
            f"| {name} | {min(took):.3f} | {statistics.median(took):.3f} | {max(took):.3f} | "
            f"{IMPORT_COST_S[name]:.3f} |"
        )
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--budgets", type=float, nargs="+", default=list(BUDGETS))
    ap.add_argument(
        "--cases", nargs="+", help="only these cases (driverlog-hard-numeric-p20, rover-n40, ...)"
    )
    ap.add_argument("--no-cli", action="store_true", help="only the library calls")
    ap.add_argument("--no-library", action="store_true", help="only the command line")
    ap.add_argument("--repeats", type=int, default=3, help="probe + command pairs per command line row")
    ap.add_argument(
        "--backends", nargs="+", choices=BACKENDS, help="only these ReCon backends (default: every one)"
    )
    ap.add_argument(
        "--imports",
        action="store_true",
        help="only measure what importing each solver module costs (--repeats fresh processes)",
    )
    args = ap.parse_args()
    if args.imports:
        return import_costs(args.repeats)
    backends = tuple(args.backends or BACKENDS)
    budgets = tuple(args.budgets)
    flexrr = flexrr_command()
    probe = startup_probe(flexrr)
    startups = [wall_of(probe)[0] for _ in range(3)]
    rows: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="flexrr-budgets-") as tmp:
        for case in cases(Path(tmp), set(args.cases) if args.cases else None):
            if not args.no_cli:
                rows += cli_rows(case, budgets, probe, startups, args.repeats, backends)
            if not args.no_library:
                rows += library_rows(case, budgets, backends)
    startup = statistics.median(startups)
    print(
        f"start-up (flexrr {probe[-1]}): median {startup:.3f} s of {len(startups)}, "
        f"min {min(startups):.3f}, max {max(startups):.3f}"
    )
    print("| case | call | T (s) | wall (s) | start-up (s) | wall − start-up (s) | bound (s) | answer | |")
    print("|---|---|---|---|---|---|---|---|---|")
    failed = 0
    for r in rows:
        ok = r.wall - r.startup <= r.bound
        failed += not ok
        print(
            f"| {r.case} | {r.what} | {r.budget:g} | {r.wall:.3f} | {r.startup:.3f} | {r.wall - r.startup:.3f} | "
            f"{r.bound:.3f} | {r.answer} | {'PASS' if ok else 'FAIL'} |"
        )
    print(f"{len(rows) - failed}/{len(rows)} rows PASS")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
