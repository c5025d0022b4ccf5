"""§7.3 (and, with --optimise, §7.4) of the thesis: how ReCon scales with the length of the DMAP.

The suites are App. B's: 405 Planetary Rover cases (plans of 1-50 actions)
and 225 DriverLog cases (1-75), from ``flexrr.generate.scaling_suite``. Each
case's plan is partially valid at step 0 (the inserted communication, the
tight bounds), so ReCon solves a DMAP over the whole plan. A case succeeds
when ReCon answers — a reconfiguration or a proof that none exists — within
the budget (60 s as in the thesis); with --optimise the answer must also be
proven optimal (Rover: minimise (comm_cost); DriverLog: minimise (fuel-used)).
Times are wall-clock per case, in the thesis' six buckets, per length class.

    python bench/recon_scaling.py --smoke              # a few cases per domain, seconds
    python bench/recon_scaling.py                      # all 630 cases, every backend
    python bench/recon_scaling.py --extended           # plans of ~100-200 actions (target: < 5 s each)
    python bench/recon_scaling.py --optimise           # §7.4 (same as bench/recon_optimise.py)
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections import Counter
from dataclasses import dataclass
from typing import Any

from flexrr import domains
from flexrr.generate import Generated, extended_suite, scaling_suite
from flexrr.lang.load import load_domain, problem_from_text
from flexrr.lang.model import FluentTerm
from flexrr.lang.planfile import parse_plan_text
from flexrr.recon.dmap import Dmap
from flexrr.recon.reconfigure import reconfigure
from flexrr.recon.result import Answer
from flexrr.task.ground import compile_expression, ground
from flexrr.task.plan import bind_plan

BUCKETS = [("very fast", 0.1), ("fast", 1.0), ("normal", 5.0), ("slow", 15.0), ("very slow", 60.0)]
CLASSES = {"rover": [(1, 10), (11, 20), (21, 30), (31, 40), (41, 50)],
           "driverlog": [(1, 15), (16, 30), (31, 45), (46, 60), (61, 75)]}
OBJECTIVE = {"rover": "comm_cost", "driverlog": "fuel-used", "zenotravel": "total-fuel-used"}
THESIS = {
    ("rover", False): "≤10 actions: 100 % < 100 ms; 11-20 stable; 41-50: ~30 % timeouts; classes > 20: 60-75 % "
                      "< 100 ms, 10-30 % fail. Mean CSP size 1500 variables / 1783 constraints (Choco, 60 s).",
    ("driverlog", False): "0-15 actions: 100 % < 100 ms; only two plans of 61-75 actions unanswered. Mean CSP "
                          "size 838 variables / 923 constraints.",
    ("rover", True): "optimality fast only up to 10 actions; from 11-20 extra time (2nd/3rd buckets); success "
                     "'still quite high'.",
    ("driverlog", True): "0-15 actions: optimum in < 100 ms for all; degrades beyond 60 actions; up to 45 actions "
                         "2 % need 15 s, most within 5 s.",
}


@dataclass
class Row:
    domain: str
    name: str
    length: int
    backend: str
    answer: str
    seconds: float
    optimal: bool | None
    variables: int
    constraints: int


def bucket(seconds: float, answered: bool) -> str:
    if not answered:
        return "failure"
    for name, limit in BUCKETS:
        if seconds <= limit:
            return name
    return "failure"


def run_case(gen: Generated, backend: str, timeout: float, optimise: bool) -> Row:
    domain = load_domain(domains.resolve_domain(gen.domain))
    task = ground(domain, problem_from_text(gen.problem_text, domain, gen.name))
    plan = bind_plan(task, parse_plan_text(gen.plan_text, gen.name), gen.name)
    objective = None
    if optimise:
        expr = compile_expression(task, FluentTerm(OBJECTIVE[gen.domain], ()))
        objective = ("minimize", expr, f"({OBJECTIVE[gen.domain]})")
    dmap = Dmap(task, plan)
    t0 = time.perf_counter()
    result = reconfigure(task, plan, 0, task.init, backend=backend, timeout_s=timeout, objective=objective,
                         dmap=dmap)
    seconds = time.perf_counter() - t0
    answered = result.status in (Answer.RECONFIGURED, Answer.INFEASIBLE, Answer.ALREADY_VALID)
    if optimise and result.status is Answer.RECONFIGURED and not result.optimal:
        answered = False
    answer = result.status.value if answered or result.status is not Answer.RECONFIGURED else "not-proven"
    stats = result.stats
    return Row(gen.domain, gen.name, gen.plan_length, backend, answer, seconds, result.optimal,
               int(stats.get("modality_variables", 0)) + int(stats.get("numeric_variables", 0)),
               int(stats.get("constraints", 0)))


def report(rows: list[Row], optimise: bool, out: Any) -> dict[str, Any]:
    summary: dict[str, Any] = {}
    for (domain, backend) in sorted({(r.domain, r.backend) for r in rows}):
        mine = [r for r in rows if r.domain == domain and r.backend == backend]
        answered = [r for r in mine if r.answer in ("reconfigured", "infeasible", "already-valid")]
        print(f"\n{domain} — backend {backend} — {len(mine)} cases"
              f"{' (optimise ' + OBJECTIVE[domain] + ')' if optimise else ''}", file=out)
        header = f"{'length':>8} {'n':>4} " + " ".join(f"{n:>10}" for n, _ in BUCKETS) + f" {'failure':>8}"
        print(header, file=out)
        classes = CLASSES.get(domain, [(1, 10**9)])
        for lo, hi in [*classes, (classes[-1][1] + 1, 10**9)]:
            group = [r for r in mine if lo <= r.length <= hi]
            if not group:
                continue
            counts = Counter(bucket(r.seconds, r.answer in ("reconfigured", "infeasible", "already-valid"))
                             for r in group)
            label = f"{lo}-{hi}" if hi < 10**9 else f"{lo}+"
            cells = " ".join(f"{100 * counts[n] / len(group):>9.1f}%" for n, _ in BUCKETS)
            print(f"{label:>8} {len(group):>4} {cells} {100 * counts['failure'] / len(group):>7.1f}%", file=out)
        times = [r.seconds for r in mine]
        within_100ms = sum(1 for r in answered if r.seconds <= 0.1) / len(mine)
        over_1s = sum(1 for r in mine if r.seconds > 1.0)
        kinds = Counter(r.answer for r in mine)
        print(f"answered {len(answered)}/{len(mine)} ({dict(kinds)}); ≤100 ms {100 * within_100ms:.1f} %; "
              f"> 1 s: {over_1s}; median {1000 * statistics.median(times):.1f} ms, max {1000 * max(times):.0f} ms; "
              f"mean model {statistics.mean(r.variables for r in mine):.0f} variables / "
              f"{statistics.mean(r.constraints for r in mine):.0f} constraints", file=out)
        print(f"thesis: {THESIS.get((domain, optimise), '-')}", file=out)
        summary[f"{domain}/{backend}"] = {"cases": len(mine), "answered": len(answered), "kinds": dict(kinds),
                                          "within_100ms": within_100ms, "over_1s": over_1s,
                                          "median_s": statistics.median(times), "max_s": max(times),
                                          "mean_variables": statistics.mean(r.variables for r in mine),
                                          "mean_constraints": statistics.mean(r.constraints for r in mine)}
    return summary


def main(argv: list[str] | None = None, optimise_default: bool = False) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--smoke", action="store_true", help="a small subset of each suite")
    parser.add_argument("--extended", action="store_true", help="the ~100-200-action suite instead")
    parser.add_argument("--optimise", action="store_true", default=optimise_default, help="§7.4: prove the optimum")
    parser.add_argument("--backends", default="search,smt,milp", help="comma-separated (default search,smt,milp)")
    parser.add_argument("--domains", default="rover,driverlog", help="comma-separated (default rover,driverlog)")
    parser.add_argument("--timeout", type=float, default=60.0, help="budget per case in seconds (default 60)")
    parser.add_argument("--json", metavar="FILE", help="write every row and the summary as JSON")
    args = parser.parse_args(argv)
    rows: list[Row] = []
    t0 = time.perf_counter()
    for domain in args.domains.split(","):
        suite = extended_suite(domain) if args.extended else scaling_suite(domain, smoke=args.smoke)
        for backend in args.backends.split(","):
            for k, gen in enumerate(suite):
                rows.append(run_case(gen, backend, args.timeout, args.optimise))
                if (k + 1) % 50 == 0:
                    print(f"  {domain}/{backend}: {k + 1}/{len(suite)} cases, {time.perf_counter() - t0:.0f} s",
                          file=sys.stderr, flush=True)
    summary = report(rows, args.optimise, sys.stdout)
    print(f"\nwall time {time.perf_counter() - t0:.1f} s", file=sys.stdout)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"summary": summary, "rows": [r.__dict__ for r in rows]}, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
