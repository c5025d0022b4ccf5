"""flexrr's Unified Planning engines beside ENHSP's, measured in one run.

1. UP's own engine test cases (examples + the loadable up_test_cases): per
   engine and mode, cases supported, solved, valid (by UP's validator; for
   validation: verdicts agreeing with it), total time.
2. The IPC-2002 numeric problems of ../shared/benchmarks as UP problems (made
   from flexrr's parse by the direct converter: UP's PDDL reader cannot read
   the zenotravel and driverlog files), ``OneshotPlanner(name="flexrr")`` vs
   ``OneshotPlanner(name="enhsp")``: coverage and the ratio of total times on
   the problems both solve.
3. The conversion overhead per call: the direct UP → flexrr conversion vs the
   PDDL-text route (UP's PDDLWriter, then flexrr's parser and grounder).

    .venv/bin/python bench/up_engines.py [--timeout 10] [--problems 20]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

from unified_planning.io import PDDLWriter
from unified_planning.shortcuts import OneshotPlanner, PlanValidator, get_environment

import flexrr
import flexrr.up
from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.task.ground import ground
from flexrr.up import suite
from flexrr.up.convert import from_up, lift, to_up

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = ROOT.parent / "shared" / "benchmarks"
IPC_2002 = ("zenotravel-numeric", "driverlog-numeric", "driverlog-hard-numeric", "rovers-numeric")


def test_cases_table(timeout: float) -> None:
    cases, skipped = suite.load_cases()
    print(f"UP engine test cases: {len(cases)} problems ({len(skipped)} up_test_cases modules do not load)")
    print(f"{'engine':<14}{'mode':<12}{'supported':>10}{'solved':>8}{'valid':>7}{'errors':>8}{'time s':>9}")
    runs = [
        ("flexrr", "oneshot"),
        ("enhsp", "oneshot"),
        ("flexrr", "validation"),
        ("flexrr-repair", "repair"),
    ]
    for engine, mode in runs:
        t0 = time.perf_counter()
        out = suite.run(cases, engine, mode, timeout=timeout)
        took = time.perf_counter() - t0
        supported = [o for o in out if o.supported]
        solved = sum(o.solved for o in supported) if mode != "validation" else len(supported)
        valid = sum(o.valid is True for o in supported)
        errors = sum(bool(o.error) for o in out)
        print(f"{engine:<14}{mode:<12}{len(supported):>10}{solved:>8}{valid:>7}{errors:>8}{took:>9.2f}")
        for o in out:
            if o.error:
                print(f"    {o.case}: {o.status} {o.error}")


def _valid(problem: object, plan: object) -> bool:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with PlanValidator(name="sequential_plan_validator") as validator:
            return bool(validator.validate(problem, plan).status.name == "VALID")


def _solve(engine: str, problem: object, timeout: float) -> tuple[bool, float, str]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with OneshotPlanner(name=engine) as planner:
            t0 = time.perf_counter()
            result = planner.solve(problem, timeout=timeout)
            took = time.perf_counter() - t0
    solved = result.plan is not None and _valid(problem, result.plan)
    return solved, took, result.status.name


def _conversion(problem: object) -> tuple[float, float, bool, float]:
    """Seconds for the direct conversion and for the PDDL-text route (the lower of 3 runs), both to a
    grounded task; whether they give the same ground actions; and the seconds of the UP walk alone."""
    direct, text, walk = [], [], []
    for _ in range(3):
        t0 = time.perf_counter()
        lift(problem)
        walk.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        a = from_up(problem).task
        direct.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        writer = PDDLWriter(problem)
        dom = domain_from_text(writer.get_domain())
        b = ground(dom, problem_from_text(writer.get_problem(), dom))
        text.append(time.perf_counter() - t0)
    same = sorted(x.name for x in a.actions) == sorted(x.name for x in b.actions)
    return min(direct), min(text), same, min(walk)


def ipc_table(timeout: float, per_domain: int) -> None:
    if not BENCHMARKS.is_dir():
        print("IPC-2002 comparison skipped: ../shared/benchmarks is absent")
        return
    print(f"\nIPC-2002 numeric, timeout {timeout:g} s, first {per_domain} problems per domain")
    print(f"{'domain':<24}{'n':>4}{'flexrr':>8}{'enhsp':>7}{'flexrr s':>10}{'enhsp s':>9}{'ratio':>7}")
    all_f, all_e, overhead, routes = [], [], [], []
    statuses: dict[str, int] = {}
    for name in IPC_2002:
        folder = BENCHMARKS / name
        problems = sorted(folder.glob("p*.pddl"))[:per_domain]
        cov_f = cov_e = 0
        both_f, both_e = [], []
        for path in problems:
            loaded = flexrr.load(folder / "domain.pddl", path)
            up_problem, _ = to_up(loaded.domain, loaded.problem)
            direct, text, same, walk = _conversion(up_problem)
            routes.append((direct, text, same, walk))
            ok_f, t_f, _ = _solve("flexrr", up_problem, timeout)
            ok_e, t_e, status = _solve("enhsp", up_problem, timeout)
            statuses[status] = statuses.get(status, 0) + 1
            overhead.append(direct / t_f if t_f > 0 else 0.0)
            cov_f += ok_f
            cov_e += ok_e
            if ok_f and ok_e:
                both_f.append(t_f)
                both_e.append(t_e)
        all_f += both_f
        all_e += both_e
        ratio = sum(both_f) / sum(both_e) if both_e else float("nan")
        print(
            f"{name:<24}{len(problems):>4}{cov_f:>8}{cov_e:>7}{sum(both_f):>10.2f}{sum(both_e):>9.2f}{ratio:>7.2f}"
        )
    ratio = sum(all_f) / sum(all_e) if all_e else float("nan")
    print(f"total time flexrr / enhsp on the problems both solve: {ratio:.2f}")
    d = statistics.median(r[0] for r in routes)
    t = statistics.median(r[1] for r in routes)
    print("enhsp answers: " + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())))
    exact = sum(r[2] for r in routes)
    print(f"both routes give the same ground actions on {exact}/{len(routes)} problems")
    print(
        f"conversion per call (median): direct {d * 1000:.1f} ms, PDDL-text route {t * 1000:.1f} ms "
        f"(text/direct {t / d:.1f}x); direct conversion = {statistics.median(overhead):.1%} of flexrr's solve call"
    )
    w = statistics.median(r[3] for r in routes)
    print(
        f"of the direct conversion, reading the UP problem takes {w * 1000:.1f} ms (median), grounding the rest"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--timeout", type=float, default=10.0, help="per planner call, seconds (default 10)")
    parser.add_argument("--problems", type=int, default=20, help="IPC problems per domain (default 20)")
    parser.add_argument("--skip-cases", action="store_true", help="only the IPC comparison")
    args = parser.parse_args()
    get_environment().credits_stream = None
    if not args.skip_cases:
        test_cases_table(min(args.timeout, 5.0))
    ipc_table(args.timeout, args.problems)
    return 0


if __name__ == "__main__":
    sys.exit(main())
