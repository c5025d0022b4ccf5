"""Benchmark: kernel replanning vs replanning from scratch on ZenoTravel (thesis §8.5, Fig. 8.1-8.4).

Cases, as in §8.5: the 7 hardest IPC-2002 numeric ZenoTravel problems
(p14-p20 of zenotravel-numeric, shipped in src/flexrr/benchmarks), each with 5 amounts of
fuel noise, in two domains:

* **normal**: the IPC-2002 domain as it is (an aircraft refuels anywhere);
* **hard**: refuel only in a city with a refuel station
  (src/flexrr/benchmarks/zenotravel-hard/domain.pddl, predicate ``(station ?c)``); the
  stations, added to each problem's ``:init`` here, are the even-numbered
  cities plus every aircraft's starting city (so that every problem stays
  solvable).

For each problem flexrr's planner finds the plan (not timed). The plan is
then executed with noise: every flight burns ``level × u`` more fuel than
modelled (``u`` uniform in [0.5, 1.5], seeded by the case; never more than
the tank holds), levels 10, 25, 50, 75 and 100 %. Before each step the plan is monitored with its kernels
(Def. 17); at the first step where it is not valid, the same repair problem
(observed state, step, plan) is solved three ways:

* **kernel**: kernel replanning as in the thesis — a patch to Kⁱ, then the
  old suffix — falling back to replanning from scratch if no patch is found
  within its budget (``lookahead=0``);
* **kernel+**: the same with the extension of §8.6: the kernels Kⁱ … Kⁱ⁺ᵏ
  are tried in the order of their estimated repaired-plan length, and the
  repaired plan is shortened by its own kernels (the steps a detour of the
  old plan or of the patch adds are dropped, as triangle tables execute the
  latest kernel that holds; :mod:`flexrr.kernel.shortcut`);
* **scratch**: replanning from scratch (the observed state to the goal).

Each repair is timed in CPU seconds (``time.process_time``, the planner
and the predictor's check included) and its plan length counted (for the
kernel: patch + old suffix, as in §8.5.2). Every plan is re-checked by the
predictor. The thesis' findings (Metric-FF, 2013): kernel replanning always
under 1 s and never slower than replanning from scratch (which took up to
25 s on the hard domain); plan lengths similar, kernel replanning slightly
shorter on the hard domain.

For each domain and each kernel method the report ends with one PASS/FAIL
line per target: faster than replanning from scratch on every case
(comparing like with like: a repair that falls back to replanning from
scratch is compared by its total time, so it counts as a failure of the
target even though it costs only its kernel checks more; when both fail,
the times to failure are compared), and mean plan length not above
scratch's over the cases both solved. For information it also gives the
mean length scratch's plans would have if they were shortened by their
kernels in the same way (not timed; the scratch baseline is the planner's
plan as it is, like the thesis' Replan).

The built-in planner breaks ties in an order that depends on Python's string
hashing, so the script re-runs itself with ``PYTHONHASHSEED=0`` (unless the
variable is set) to make a run reproducible.

Usage::

    .venv/bin/python bench/kernel_replanning.py            # 70 cases (tens of minutes)
    .venv/bin/python bench/kernel_replanning.py --smoke    # 8 cases, under 2 minutes
    .venv/bin/python bench/kernel_replanning.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from flexrr import benchmarks as shipped_benchmarks
from flexrr.experiment.jobs import execute_with_fuel_noise, with_stations
from flexrr.kernel.kernel import KernelSet
from flexrr.kernel.regress import compute_kernels
from flexrr.kernel.replan import RepairStatus, ReplanOptions, ReplanResult, kernel_replan, replan_from_scratch
from flexrr.kernel.shortcut import shortcut
from flexrr.lang.load import load_domain, problem_from_text
from flexrr.lang.model import Domain
from flexrr.plan.planner import PlanStatus, plan
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import Plan
from flexrr.task.task import State, Task

HERE = Path(__file__).resolve().parent
DEFAULT_BENCHMARKS = shipped_benchmarks.root()  # the IPC-2002 ZenoTravel problems shipped with flexrr
HARD_DOMAIN = shipped_benchmarks.zenotravel_hard_domain()
PROBLEMS = tuple(range(14, 21))
LEVELS = (0.10, 0.25, 0.50, 0.75, 1.00)


def load_case(benchmarks: Path, variant: str, problem: int) -> Task:
    folder = benchmarks / "zenotravel-numeric"
    text = (folder / f"p{problem:02d}.pddl").read_text()
    domain: Domain
    if variant == "hard":
        domain = load_domain(HARD_DOMAIN)
        text = with_stations(text)
    else:
        domain = load_domain(folder / "domain.pddl")
    return ground(domain, problem_from_text(text, domain, f"{variant}-p{problem:02d}.pddl"))


@dataclass
class Repair:
    status: str
    cpu_s: float
    length: int  # of the plan to run from the observed state (patch + old suffix for a patch)
    patch: int  # patch length (0 unless patched)
    kernel: int | None  # the kernel the patch reaches
    # (kernel, or None for the goal; outcome; CPU seconds) of each planning call or dead-end check
    attempts: list[tuple[int | None, str, float]]
    dropped: int = 0  # steps the shortcut by the kernels dropped (included in length)
    # scratch only: the length of its plan shortened by its kernels as kernel+ does (not timed)
    shortened: int | None = None

    @property
    def overhead_s(self) -> float:
        """CPU seconds spent on kernels (the cost of a repair that then falls back to replanning from scratch)."""
        return sum(cpu for kernel, _, cpu in self.attempts if kernel is not None)


@dataclass
class Row:
    variant: str
    problem: int
    level: float
    plan_length: int
    plan_s: float
    failed_at: int | None
    kernel: Repair | None
    kernel_plus: Repair | None
    scratch: Repair | None


def _repair(result: ReplanResult, task: Task, state: State, window: int = 0) -> Repair:
    if result.status in (RepairStatus.PATCHED, RepairStatus.REPLANNED):
        assert predict(task, result.plan, state).status is Status.VALID  # kernel_replan checked it too
    attempts = [(a.kernel, a.status, a.cpu_s) for a in result.attempts]
    shortened = None
    if window and result.kernels is not None and result.kernels.kernels[0].holds(state, task.tolerance):
        short = shortcut(result.kernels, state, window=window)
        assert predict(task, short.plan, state).status is Status.VALID
        shortened = len(short.plan)
    return Repair(
        result.status.value,
        result.cpu_s,
        len(result.plan),
        len(result.patch),
        result.kernel,
        attempts,
        len(result.dropped),
        shortened,
    )


def run_case(
    task: Task,
    plan_: Plan,
    kernels: KernelSet,
    variant: str,
    problem: int,
    level: float,
    plan_s: float,
    args: argparse.Namespace,
) -> Row:
    found = execute_with_fuel_noise(task, plan_, kernels, level, f"{variant}-{problem}-{level}")
    row = Row(variant, problem, level, len(plan_), plan_s, None, None, None, None)
    if found is None:
        return row
    step, state = found
    row.failed_at = step
    budgets = ReplanOptions(timeout_s=args.kernel_timeout, scratch_timeout_s=args.scratch_timeout)
    row.kernel = _repair(kernel_replan(task, plan_, step, state, kernels, budgets), task, state)
    plus = kernel_replan(
        task,
        plan_,
        step,
        state,
        kernels,
        replace(budgets, lookahead=args.lookahead, shortcut_window=args.shortcut_window),
    )
    row.kernel_plus = _repair(plus, task, state)
    row.scratch = _repair(
        replan_from_scratch(task, state, timeout_s=args.scratch_timeout), task, state, args.shortcut_window
    )
    return row


def _repair_of(doc: dict[str, Any] | None) -> Repair | None:
    if doc is None:
        return None
    return Repair(**{**doc, "attempts": [tuple(a) for a in doc["attempts"]]})


def _row(doc: dict[str, Any]) -> Row:
    """A row read back from ``--json`` output."""
    return Row(
        doc["variant"],
        doc["problem"],
        doc["level"],
        doc["plan_length"],
        doc["plan_s"],
        doc["failed_at"],
        _repair_of(doc["kernel"]),
        _repair_of(doc["kernel_plus"]),
        _repair_of(doc["scratch"]),
    )


def _fmt(r: Repair | None) -> str:
    if r is None:
        return f"{'—':>24}"
    how = {"patched": f"K^{r.kernel}+{r.patch}", "replanned": "scratch", "failed": "failed"}.get(
        r.status, r.status
    )
    if r.dropped:
        how += f"-{r.dropped}"
    return f"{how:>10} {r.length:>4} {r.cpu_s:>8.3f}s"


def report(rows: list[Row]) -> None:
    print(
        f"kernel replanning vs replanning from scratch, ZenoTravel (§8.5), Python {platform.python_version()}"
    )
    header = (
        f"{'domain':>6} {'prob':>4} {'noise':>5} {'plan':>4} {'fail@':>5} | {'kernel: how len cpu':>24} |"
        f" {'kernel+: how len cpu':>24} | {'scratch: how len cpu':>24} | faster: kernel kernel+ (fb: fell back)"
    )
    targets: list[str] = []
    for variant in sorted({r.variant for r in rows}, key=["normal", "hard"].index):
        print()
        print(header)
        for r in (r for r in rows if r.variant == variant):
            fail = "-" if r.failed_at is None else str(r.failed_at)
            print(
                f"{r.variant:>6} {f'p{r.problem:02d}':>4} {r.level:>5.2f} {r.plan_length:>4} {fail:>5} |"
                f" {_fmt(r.kernel)} | {_fmt(r.kernel_plus)} | {_fmt(r.scratch)} |"
                f" {_faster_cell(r.kernel, r.scratch)} {_faster_cell(r.kernel_plus, r.scratch)}"
            )
        targets += summary(variant, [r for r in rows if r.variant == variant])
    print()
    print("targets (PASS/FAIL in this run):")
    for line in targets:
        print(f"  {line}")


def _solved(r: Repair) -> bool:
    return r.status != "failed"


def _fell_back(k: Repair) -> bool:
    """The kernel method gave up on the kernels and ran the same search as scratch."""
    return any(kernel is None for kernel, _, _ in k.attempts)


def _beats(k: Repair, s: Repair) -> bool:
    """Like with like: a solution beats a failure; otherwise the shorter CPU time (to a plan or to failure).

    A fallback runs the very search that scratch runs, after its kernel checks: it is never faster
    (when its clock says so, that is timing noise).
    """
    if _fell_back(k):
        return False
    if _solved(k) != _solved(s):
        return _solved(k)
    return k.cpu_s < s.cpu_s


def _faster_cell(k: Repair | None, s: Repair | None) -> str:
    if k is None or s is None:
        return f"{'':>6}"
    return f"{'fb' if _fell_back(k) else 'yes' if _beats(k, s) else 'NO':>6}"


Pick = Callable[[Row], "Repair | None"]


def _pairs(rows: list[Row], pick: Pick) -> list[tuple[Row, Repair, Repair]]:
    """The cases that needed a repair, with the repair picked and the one from scratch."""
    out = []
    for r in rows:
        k, s = pick(r), r.scratch
        if k is not None and s is not None:
            out.append((r, k, s))
    return out


def summary(variant: str, rows: list[Row]) -> list[str]:
    """Print the summary of one domain; return its PASS/FAIL lines."""
    repaired = _pairs(rows, lambda r: r.kernel)
    print(f"  {variant}: {len(rows)} cases, {len(repaired)} became not valid under noise")
    if not repaired:
        return []
    picks: tuple[tuple[str, Pick], ...] = (
        ("kernel", lambda r: r.kernel),
        ("kernel+", lambda r: r.kernel_plus),
    )
    targets = []
    for label, pick in picks:
        cases = _pairs(rows, pick)
        patched = [(r, k, sc) for r, k, sc in cases if k.status == "patched"]
        fallback = [(r, k, sc) for r, k, sc in cases if k.status != "patched"]
        print(f"  {label:>8}: patched {len(patched)}/{len(cases)}")
        if patched:
            ks = [k for _, k, _ in patched]
            print(
                f"  {'':>8}  on those: faster than scratch on {sum(1 for _, k, sc in patched if _beats(k, sc))}"
                f"/{len(patched)}, cpu max {max(k.cpu_s for k in ks):.3f}s median"
                f" {statistics.median(k.cpu_s for k in ks):.3f}s, under 1 s on {sum(1 for k in ks if k.cpu_s < 1)}"
                f"/{len(patched)} (scratch on the same cases: median"
                f" {statistics.median(sc.cpu_s for _, _, sc in patched):.3f}s)"
            )
        if fallback:
            print(
                f"  {'':>8}  no kernel tried is reachable on {len(fallback)}: fell back to scratch after"
                f" {max(k.overhead_s for _, k, _ in fallback):.3f}s at most on kernels;"
                f" {sum(1 for _, k, _ in fallback if k.status == 'failed')} of these then failed"
                f" (scratch alone failed on {sum(1 for _, _, sc in fallback if sc.status == 'failed')})"
            )
        faster = sum(1 for _, k, sc in cases if _beats(k, sc))
        verdict = "PASS" if faster == len(cases) else "FAIL"
        note = ""
        fell_back = [k for _, k, _ in cases if _fell_back(k)]
        if fell_back:
            note = (
                f"; not faster: {len(fell_back)} fallback(s) to replanning from scratch, where no kernel tried"
                f" is reachable, each costing scratch's search plus its kernel checks"
                f" ({max(k.overhead_s for k in fell_back):.3f}s at most)"
            )
        targets.append(
            f"{variant:>6} {label:<8} faster than scratch on every case: {verdict} ({faster}/{len(cases)}{note})"
        )
        both = [(k, sc) for _, k, sc in cases if _solved(k) and _solved(sc)]
        if both:
            mean_k = statistics.mean(k.length for k, _ in both)
            mean_s = statistics.mean(sc.length for _, sc in both)
            print(
                f"  {'':>8}  mean plan length {mean_k:.2f} vs scratch {mean_s:.2f}"
                f" (over the {len(both)} cases both solved); never longer on average per problem:"
                f" {_never_longer(cases)}"
            )
            verdict = "PASS" if mean_k <= mean_s else "FAIL"
            targets.append(
                f"{variant:>6} {label:<8} mean plan length not above scratch's: {verdict}"
                f" ({mean_k:.2f} vs {mean_s:.2f} over {len(both)} cases both solved)"
            )
    scratch = [s for _, _, s in repaired]
    print(
        f"   scratch: solved {sum(1 for s in scratch if _solved(s))}/{len(scratch)};"
        f" cpu max {max(s.cpu_s for s in scratch):.3f}s median {statistics.median(s.cpu_s for s in scratch):.3f}s"
    )
    shortened = [s.shortened for s in scratch if _solved(s) and s.shortened is not None]
    if shortened:
        print(
            f"  {'':>8}  (for information: scratch's plans shortened by their kernels as kernel+ does would"
            f" have mean length {statistics.mean(shortened):.2f} over {len(shortened)} cases; not timed)"
        )
    print(
        "    thesis: kernel replanning always under 1 s and never slower than from scratch (up to 25 s on"
        " the hard domain); plan lengths similar, kernel replanning slightly shorter on the hard domain"
    )
    return targets


def _never_longer(cases: list[tuple[Row, Repair, Repair]]) -> str:
    worse = []
    for p in sorted({r.problem for r, _, _ in cases}):
        both = [(k, s) for r, k, s in cases if r.problem == p and _solved(k) and _solved(s)]
        if both and statistics.mean(k.length for k, _ in both) > statistics.mean(s.length for _, s in both):
            worse.append(f"p{p:02d}")
    return "yes" if not worse else f"no (longer on {', '.join(worse)})"


def main(argv: list[str] | None = None) -> int:
    if argv is None and os.environ.get("PYTHONHASHSEED") is None:
        # the built-in planner's choices depend on the order of string-keyed sets (hash randomisation):
        # fix the hash seed so that a run is reproducible
        os.execve(
            sys.executable, [sys.executable, __file__, *sys.argv[1:]], {**os.environ, "PYTHONHASHSEED": "0"}
        )
    parser = argparse.ArgumentParser(
        description="Kernel replanning vs replanning from scratch on ZenoTravel normal and hard (thesis §8.5).",
        epilog="Exit 1 when a repaired plan fails the predictor's check or an original plan cannot be found.",
    )
    parser.add_argument(
        "--benchmarks",
        type=Path,
        default=DEFAULT_BENCHMARKS,
        help="a folder with zenotravel-numeric/ (default: the shipped one)",
    )
    parser.add_argument("--domains", nargs="+", choices=["normal", "hard"], default=["normal", "hard"])
    parser.add_argument("--problems", type=int, nargs="+", default=list(PROBLEMS), metavar="N")
    parser.add_argument("--levels", type=float, nargs="+", default=list(LEVELS), metavar="L")
    parser.add_argument(
        "--plan-timeout", type=float, default=300.0, metavar="S", help="for the original plans"
    )
    parser.add_argument("--kernel-timeout", type=float, default=30.0, metavar="S", help="patch budget")
    parser.add_argument(
        "--scratch-timeout", type=float, default=170.0, metavar="S", help="as the thesis' Replan"
    )
    parser.add_argument(
        "--lookahead", type=int, default=5, metavar="K", help="kernels tried after K^i by kernel+"
    )
    parser.add_argument(
        "--shortcut-window",
        type=int,
        default=8,
        metavar="W",
        help="kernels tested ahead at each step when kernel+ shortens its plan (0: no shortcut)",
    )
    parser.add_argument("--smoke", action="store_true", help="p14 and p15, two noise levels: under 2 minutes")
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write the rows as JSON")
    parser.add_argument(
        "--report", type=Path, metavar="FILE", help="print the report of a run saved with --json"
    )
    args = parser.parse_args(argv)
    if args.report is not None:
        report([_row(d) for d in json.loads(args.report.read_text())])
        return 0
    if args.smoke:
        args.problems, args.levels = [14, 15], [0.25, 1.0]
        args.kernel_timeout, args.scratch_timeout, args.plan_timeout = 10.0, 30.0, 60.0
    if not (args.benchmarks / "zenotravel-numeric").is_dir():
        print(f"no zenotravel-numeric under {args.benchmarks}", file=sys.stderr)
        return 1
    rows: list[Row] = []
    for variant in args.domains:
        for problem in args.problems:
            task = load_case(args.benchmarks, variant, problem)
            t0 = time.process_time()
            found = plan(task, timeout_s=args.plan_timeout)
            plan_s = time.process_time() - t0
            if found.status is not PlanStatus.SOLVED or predict(task, found.plan).status is not Status.VALID:
                print(f"{variant} p{problem:02d}: no valid plan ({found.status.value})", file=sys.stderr)
                return 1
            kernels = compute_kernels(task, found.plan)
            for level in args.levels:
                row = run_case(task, found.plan, kernels, variant, problem, level, plan_s, args)
                rows.append(row)
                print(
                    f"  {variant} p{problem:02d} noise {level:.2f}: plan {row.plan_length} (found in {plan_s:.1f}s),"
                    f" fails at {row.failed_at}; kernel {_fmt(row.kernel)}; scratch {_fmt(row.scratch)}",
                    file=sys.stderr,
                    flush=True,
                )
    report(rows)
    if args.json is not None:
        args.json.write_text(json.dumps([asdict(r) for r in rows], indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
