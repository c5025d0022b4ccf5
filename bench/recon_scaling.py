"""§7.3 (and, with --optimise, §7.4) of the thesis: how ReCon scales with the length of the DMAP.

The suites are App. B's: 405 Planetary Rover cases (plans of 1-50 actions)
and 225 DriverLog cases (1-75), from ``flexrr.generate.scaling_suite``; with
--extended, plans of about 100, 150 and 200 actions (``extended_suite``).
Each case's plan is partially valid at step 0 (the inserted communication,
the tight bounds), so ReCon solves a DMAP over the whole plan. A case is
answered when ReCon gives a reconfiguration (the fewest changes, proven) or
a proof that none exists within the budget (60 s as in the thesis); with
--optimise the reconfiguration must also be proven optimal (Rover: minimise
``(comm_cost)``; DriverLog: minimise ``(fuel-used)``), as in §7.4.

A case's time is the wall-clock time of compiling the plan's DMAP model
(``Dmap``), deriving the instance from the observed state, solving it and
re-checking the answer with the predictor; generating and grounding the
problem are not counted. Each backend is warmed up on one case first (its
imports: z3, HiGHS) so the first case does not pay them. Times are reported
in the thesis' six buckets per length class, beside the thesis' figures for
that class (read off its Figs. 7.8-7.11 and their text), with the CPU time
too: on a loaded machine wall-clock times grow, CPU times much less.

    python bench/recon_scaling.py --smoke              # ~20 cases per domain, seconds
    python bench/recon_scaling.py                      # all 630 cases, the default backend
    python bench/recon_scaling.py --backends auto,search,milp,smt
    python bench/recon_scaling.py --extended           # ~100-200 actions (target: each <= 5 s)
    python bench/recon_scaling.py --optimise           # §7.4 (same as bench/recon_optimise.py)

Targets (a PASS/FAIL line each, on wall-clock time, with the verdict on CPU
time beside it): §7.3 — every case answered, >= 95 % within 100 ms, none
above 1 s; --extended — every case answered within 5 s; --optimise —
optimality proven for every case of up to 50 actions within 10 s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections import Counter
from dataclasses import asdict, dataclass
from typing import Any

from flexrr import domains
from flexrr.generate import Generated, extended_suite, scaling_suite
from flexrr.lang.load import load_domain, problem_from_text
from flexrr.lang.model import FluentTerm
from flexrr.lang.planfile import parse_plan_text
from flexrr.recon.backends import DEFAULT_BACKEND
from flexrr.recon.dmap import Dmap
from flexrr.recon.reconfigure import reconfigure
from flexrr.recon.result import Answer
from flexrr.task.ground import compile_expression, ground
from flexrr.task.plan import bind_plan
from flexrr.task.task import Task

BUCKETS = [("very fast", 0.1), ("fast", 1.0), ("normal", 5.0), ("slow", 15.0), ("very slow", 60.0)]
CLASSES = {
    "rover": [(1, 10), (11, 20), (21, 30), (31, 40), (41, 50)],
    "driverlog": [(1, 15), (16, 30), (31, 45), (46, 60), (61, 75)],
}
EXTENDED_CLASSES = [(1, 125), (126, 175), (176, 10**9)]
OBJECTIVE = {"rover": "comm_cost", "driverlog": "fuel-used", "zenotravel": "total-fuel-used"}
ANSWERED = ("reconfigured", "infeasible", "already-valid")

# The thesis' figures per length class (Choco, 2.53 GHz Core 2 Duo, 60 s): what Figs. 7.8-7.11 and their text say.
THESIS_CLASS: dict[tuple[str, bool], dict[tuple[int, int], str]] = {
    ("rover", False): {
        (1, 10): "100 % very fast",
        (11, 20): "stable: mostly very fast, few > 1 s",
        (21, 30): "60-75 % very fast, 10-30 % fail",
        (31, 40): "60-75 % very fast, 10-30 % fail",
        (41, 50): "60-75 % very fast, ~30 % fail",
    },
    ("driverlog", False): {
        (1, 15): "100 % very fast",
        (16, 30): "efficient (degrades slowly)",
        (31, 45): "degrades slowly",
        (46, 60): "degrades slowly",
        (61, 75): "2 plans unanswered",
    },
    ("rover", True): {
        (1, 10): "efficient (mostly very fast)",
        (11, 20): "extra time: fast/normal buckets",
        (21, 30): "success 'still quite high'",
        (31, 40): "success 'still quite high'",
        (41, 50): "success 'still quite high'",
    },
    ("driverlog", True): {
        (1, 15): "100 % very fast",
        (16, 30): "most <= 5 s, 2 % ~15 s",
        (31, 45): "most <= 5 s, 2 % ~15 s",
        (46, 60): "degrades",
        (61, 75): "degrades beyond 60 actions",
    },
}
THESIS_SIZE = {"rover": "1500 variables / 1783 constraints", "driverlog": "838 variables / 923 constraints"}


@dataclass
class Row:
    domain: str
    name: str
    length: int
    backend: str
    answer: str
    seconds: float
    cpu_seconds: float
    optimal: bool | None
    changed: int | None
    variables: int
    constraints: int
    nodes: int
    detail: str


def bucket(seconds: float, answered: bool) -> str:
    if not answered:
        return "failure"
    for name, limit in BUCKETS:
        if seconds <= limit:
            return name
    return "failure"


def load_case(gen: Generated) -> tuple[Task, Any]:
    domain = load_domain(domains.resolve_domain(gen.domain))
    task = ground(domain, problem_from_text(gen.problem_text, domain, gen.name))
    plan = bind_plan(task, parse_plan_text(gen.plan_text, gen.name), gen.name)
    return task, plan


def run_case(gen: Generated, backend: str, timeout: float, optimise: bool) -> Row:
    task, plan = load_case(gen)
    objective = None
    if optimise:
        expr = compile_expression(task, FluentTerm(OBJECTIVE[gen.domain], ()))
        objective = ("minimize", expr, f"({OBJECTIVE[gen.domain]})")
    t0, c0 = time.perf_counter(), time.process_time()
    dmap = Dmap(task, plan)
    result = reconfigure(
        task, plan, 0, task.init, backend=backend, timeout_s=timeout, objective=objective, dmap=dmap
    )
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    if backend == "portfolio":  # the workers' CPU time (reconfigure's cpu_s counts waited-for children)
        cpu = max(cpu, float(result.stats.get("cpu_s", 0.0)))
    answered = result.status in (Answer.RECONFIGURED, Answer.INFEASIBLE, Answer.ALREADY_VALID)
    if result.status is Answer.RECONFIGURED and not result.optimal:
        answered = False  # fewest changes (or the objective's optimum) not proven
    answer = result.status.value if answered or result.status is not Answer.RECONFIGURED else "not-proven"
    stats = result.stats
    return Row(
        gen.domain,
        gen.name,
        gen.plan_length,
        backend,
        answer,
        seconds,
        cpu,
        result.optimal,
        result.changed,
        int(stats.get("modality_variables", 0)) + int(stats.get("numeric_variables", 0)),
        int(stats.get("constraints", 0)),
        int(stats.get("nodes", 0)),
        result.detail,
    )


def warm_up(backend: str, optimise: bool) -> None:
    """Import what the backend needs (z3, HiGHS, numpy) before anything is timed."""
    gen = scaling_suite("rover", smoke=True)[5]
    run_case(gen, backend, 10.0, optimise)


def classes_of(domain: str, extended: bool) -> list[tuple[int, int]]:
    return EXTENDED_CLASSES if extended else CLASSES.get(domain, [(1, 10**9)])


def report(rows: list[Row], optimise: bool, extended: bool, out: Any) -> tuple[dict[str, Any], list[str]]:
    """Print the tables; return the summary and the PASS/FAIL lines."""
    summary: dict[str, Any] = {}
    verdicts: list[str] = []
    for domain, backend in sorted({(r.domain, r.backend) for r in rows}):
        mine = [r for r in rows if r.domain == domain and r.backend == backend]
        answered = [r for r in mine if r.answer in ANSWERED]
        goal = f" (optimise: minimise ({OBJECTIVE[domain]}))" if optimise else ""
        print(f"\n{domain} — backend {backend} — {len(mine)} cases{goal}", file=out)
        header = f"{'length':>8} {'n':>4} " + " ".join(f"{n:>10}" for n, _ in BUCKETS) + f" {'failure':>8}"
        thesis = {} if extended else THESIS_CLASS.get((domain, optimise), {})
        print(header + ("   thesis (Choco, 60 s)" if thesis else ""), file=out)
        for lo, hi in classes_of(domain, extended):
            group = [r for r in mine if lo <= r.length <= hi]
            if not group:
                continue
            counts = Counter(bucket(r.seconds, r.answer in ANSWERED) for r in group)
            label = f"{lo}-{hi}" if hi < 10**9 else f"{lo}+"
            cells = " ".join(f"{100 * counts[n] / len(group):>9.1f}%" for n, _ in BUCKETS)
            fail = 100 * counts["failure"] / len(group)
            print(f"{label:>8} {len(group):>4} {cells} {fail:>7.1f}%   {thesis.get((lo, hi), '')}", file=out)
        times = [r.seconds for r in mine]
        cpus = [r.cpu_seconds for r in mine]
        within_100ms = sum(1 for r in answered if r.seconds <= 0.1) / len(mine)
        over_1s = sum(1 for r in mine if r.seconds > 1.0)
        kinds = Counter(r.answer for r in mine)
        mean_vars = statistics.mean(r.variables for r in mine)
        mean_cons = statistics.mean(r.constraints for r in mine)
        print(
            f"answered {len(answered)}/{len(mine)} ({dict(kinds)}); <= 100 ms {100 * within_100ms:.1f} %; "
            f"> 1 s: {over_1s}; wall median {1000 * statistics.median(times):.1f} ms, "
            f"max {1000 * max(times):.0f} ms; CPU median {1000 * statistics.median(cpus):.1f} ms, "
            f"max {1000 * max(cpus):.0f} ms",
            file=out,
        )
        print(
            f"mean DMAP model {mean_vars:.0f} variables / {mean_cons:.0f} constraints "
            f"(thesis' Choco CSP: {THESIS_SIZE.get(domain, '-')})",
            file=out,
        )
        slowest = max(mine, key=lambda r: r.seconds)
        print(
            f"slowest: {slowest.name} ({slowest.length} actions) {slowest.seconds:.3f} s, "
            f"{slowest.answer}, {slowest.detail}",
            file=out,
        )
        verdicts.extend(_verdicts(domain, backend, mine, answered, optimise, extended))
        summary[f"{domain}/{backend}"] = {
            "cases": len(mine),
            "answered": len(answered),
            "kinds": dict(kinds),
            "within_100ms": within_100ms,
            "over_1s": over_1s,
            "median_s": statistics.median(times),
            "max_s": max(times),
            "median_cpu_s": statistics.median(cpus),
            "max_cpu_s": max(cpus),
            "mean_variables": mean_vars,
            "mean_constraints": mean_cons,
        }
    return summary, verdicts


def _verdicts(
    domain: str, backend: str, mine: list[Row], answered: list[Row], optimise: bool, extended: bool
) -> list[str]:
    """PASS/FAIL per target, on wall-clock time (the target) and, in brackets, on CPU time."""
    where = f"{domain}/{backend}"

    def line(ok: bool, ok_cpu: bool, text: str, text_cpu: str) -> str:
        return f"{'PASS' if ok else 'FAIL'} {where}: {text}  [CPU time: {'PASS' if ok_cpu else 'FAIL'}, {text_cpu}]"

    def wall(r: Row) -> float:
        return r.seconds

    def cpu(r: Row) -> float:
        return r.cpu_seconds

    if optimise:
        upto50 = [r for r in mine if r.length <= 50]
        proven = [sum(1 for r in upto50 if r.answer in ANSWERED and t(r) <= 10.0) for t in (wall, cpu)]
        overall = sum(1 for r in mine if r.answer in ANSWERED and r.seconds <= 10.0)
        return [
            line(
                proven[0] == len(upto50),
                proven[1] == len(upto50),
                f"optimum (or infeasibility) proven within 10 s for {proven[0]}/{len(upto50)} cases "
                f"of <= 50 actions (target: all; all lengths: {overall}/{len(mine)})",
                f"{proven[1]}/{len(upto50)}",
            )
        ]
    if extended:
        fast = [sum(1 for r in answered if t(r) <= 5.0) for t in (wall, cpu)]
        return [
            line(
                fast[0] == len(mine),
                fast[1] == len(mine),
                f"{fast[0]}/{len(mine)} cases answered within 5 s (target: all)",
                f"{fast[1]}/{len(mine)}",
            )
        ]
    within = [sum(1 for r in answered if t(r) <= 0.1) for t in (wall, cpu)]
    over = [sum(1 for r in mine if t(r) > 1.0) for t in (wall, cpu)]
    share = [100 * w / len(mine) for w in within]
    return [
        line(
            len(answered) == len(mine),
            len(answered) == len(mine),
            f"{len(answered)}/{len(mine)} cases answered (target: all)",
            f"{len(answered)}/{len(mine)}",
        ),
        line(
            share[0] >= 95.0,
            share[1] >= 95.0,
            f"{share[0]:.1f} % within 100 ms (target: >= 95 %)",
            f"{share[1]:.1f} %",
        ),
        line(over[0] == 0, over[1] == 0, f"{over[0]} case(s) above 1 s (target: none)", f"{over[1]}"),
    ]


def main(argv: list[str] | None = None, optimise_default: bool = False) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--smoke", action="store_true", help="a small subset of each suite")
    parser.add_argument("--extended", action="store_true", help="the ~100-200-action suite instead")
    parser.add_argument(
        "--optimise", action="store_true", default=optimise_default, help="§7.4: prove the optimum"
    )
    parser.add_argument(
        "--backends",
        default=DEFAULT_BACKEND,
        help=f"comma-separated: auto, search, milp, smt, portfolio (default {DEFAULT_BACKEND})",
    )
    parser.add_argument(
        "--domains", default="rover,driverlog", help="comma-separated (default rover,driverlog)"
    )
    parser.add_argument("--timeout", type=float, default=60.0, help="budget per case in seconds (default 60)")
    parser.add_argument("--json", metavar="FILE", help="write every row and the summary as JSON")
    args = parser.parse_args(argv)
    rows: list[Row] = []
    t0 = time.perf_counter()
    backends = args.backends.split(",")
    for backend in backends:
        warm_up(backend, args.optimise)
    for domain in args.domains.split(","):
        if args.extended:
            suite = extended_suite(domain, per_size=1 if args.smoke else 3)
        else:
            suite = scaling_suite(domain, smoke=args.smoke)
        for backend in backends:
            for k, gen in enumerate(suite):
                rows.append(run_case(gen, backend, args.timeout, args.optimise))
                if (k + 1) % 50 == 0:
                    print(
                        f"  {domain}/{backend}: {k + 1}/{len(suite)} cases, {time.perf_counter() - t0:.0f} s",
                        file=sys.stderr,
                        flush=True,
                    )
    summary, verdicts = report(rows, args.optimise, args.extended, sys.stdout)
    print("", file=sys.stdout)
    for v in verdicts:
        print(v, file=sys.stdout)
    print(
        f"\nwall time {time.perf_counter() - t0:.1f} s (cases are generated and grounded outside the timings)",
        file=sys.stdout,
    )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(
                {"summary": summary, "verdicts": verdicts, "rows": [asdict(r) for r in rows]}, fh, indent=1
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
