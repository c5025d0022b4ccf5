"""Benchmark: the cost of one monitoring step, kernel check (Def. 17) vs simulation (the predictor).

Monitoring (Alg. 2) classifies the plan before every step from the observed
state Sⁱ. The predictor simulates the remaining n − i steps
(``predict(task, plan, Sⁱ, i)``); with kernels it is one check of Sⁱ
against Kⁱ (``classify(kernels, Sⁱ, i)``), whose size does not grow with
what is left of the plan.

Plans: the chain rover (bench/data/chain-rover/domain.pddl, the ReCon
tests' generated-like domain): a line of sites, a plan that drives along it and looks at each site, every modality
drawn at random, numeric goals on time and data with some slack, so that
the plan is valid and the predictor has to simulate all of it. Plan lengths
10 … 200 in the same run. The observed states come from one execution with
noise (each step uses 0-3 % more power and time than modelled), so they
are off the nominal trajectory; both methods must give the same status on
every step, or the run exits 1.

Only the checks are timed (``time.perf_counter``): a sample runs the whole
execution's monitoring (every step i = 0 … n−1) enough times to last at
least ``--min-sample`` seconds; the best of ``--repeat`` samples counts. The
figure reported is the mean cost of one monitoring step over the execution,
and separately the cost at step 0 (the predictor's worst case). Kernel
construction (once per plan, Alg. 6-8) is timed apart.

Usage::

    .venv/bin/python bench/kernel_monitoring.py            # lengths 10 20 50 100 200
    .venv/bin/python bench/kernel_monitoring.py --quick    # fewer samples
    .venv/bin/python bench/kernel_monitoring.py --json     # machine-readable result on stdout

Target: at 50 steps kernel monitoring at least 10× cheaper, and flat in the
plan length (here: the kernel's cost per step at the longest plan within 2×
of that at the shortest). The run prints one PASS/FAIL line per target and
exits 1 when the statuses disagree or the 50-step ratio is below 10.
"""

from __future__ import annotations

import argparse
import itertools
import json
import platform
import random
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from flexrr.kernel.monitor import classify
from flexrr.kernel.regress import compute_kernels
from flexrr.lang.load import load_domain, problem_from_text
from flexrr.lang.planfile import parse_plan_text
from flexrr.simulate.apply import apply
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, bind_plan
from flexrr.task.task import State, Task

TARGET_RATIO_AT_50 = 10.0
# "flat": the kernel's cost per step at the longest plan at most this many times that at the shortest
FLAT_FACTOR = 2.0

CHAIN_DOMAIN = Path(__file__).resolve().parent / "data" / "chain-rover" / "domain.pddl"
COST = {
    "safe": (1, 3),
    "cruise": (2, 2),
    "agile": (4, 1),
    "lr": (1, 1),
    "hr": (3, 1),
}  # (power, time) per unit


def chain_rover(length: int, seed: int) -> tuple[Task, Plan]:
    """A chain-rover task and a valid plan of ``length`` steps (drive, look, drive, look, …)."""
    rng = random.Random(seed)
    sites = [f"s{k}" for k in range(length // 2 + 1)]
    legs = [(a, b, rng.randint(1, 9)) for a, b in itertools.pairwise(sites)]
    steps: list[str] = []
    power = time_used = data = 0
    for a, b, d in legs:
        drive = rng.choice(["safe", "cruise", "agile"])
        look = rng.choice(["lr", "hr"])
        steps += [f"(drive {a} {b}) @{drive}", f"(look {b}) @{look}"]
        power += COST[drive][0] * d + COST[look][0]
        time_used += COST[drive][1] * d + 1
        data += 1 if look == "lr" else 3
    steps = steps[:length]
    facts = ["(at s0)"]
    for a, b, d in legs:
        facts += [f"(road {a} {b})", f"(= (dist {a} {b}) {d})"]
    facts += [f"(= (power) {int(power * 1.5) + 10})", "(= (time) 0)", "(= (data) 0)"]
    visited = sorted({s.split()[1].rstrip(")") for s in steps if s.startswith("(look")})
    goal = [
        *(f"(seen {s})" for s in visited),
        f"(<= (time) {int(time_used * 1.5) + 10})",
        f"(>= (data) {data // 2})",
    ]
    problem = (
        f"(define (problem chain-{length}-{seed}) (:domain chain-rover) (:objects {' '.join(sites)} - site)"
        f" (:init {' '.join(facts)}) (:goal (and {' '.join(goal)})))"
    )
    domain = load_domain(CHAIN_DOMAIN)
    task = ground(domain, problem_from_text(problem, domain, f"chain-{length}.pddl"))
    plan = bind_plan(task, parse_plan_text("\n".join(steps), "chain.plan"))
    if predict(task, plan).status is not Status.VALID:
        raise AssertionError(f"the generated chain-rover plan of {length} steps is not valid")
    return task, plan


def noisy_execution(task: Task, plan: Plan, seed: int) -> list[State]:
    """The states observed before each step when every step uses 0-3 % more power and time than modelled."""
    rng = random.Random(seed)
    power, time_ = task.fluent_ids["(power)"], task.fluent_ids["(time)"]
    states = [task.init]
    for step in plan:
        before = states[-1]
        after = apply(before, step.action, step.modality)
        values = list(after.values)
        for f in (power, time_):
            values[f] = before.values[f] + (after.values[f] - before.values[f]) * (1 + rng.uniform(0, 0.03))
        states.append(State(after.atoms, tuple(values)))
    return states[:-1]


def best_per_call(run: Callable[[], object], calls: int, min_sample: float, repeat: int) -> float:
    """Seconds per call: the best of ``repeat`` samples, each lasting at least ``min_sample`` seconds."""
    loops = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(loops):
            run()
        if time.perf_counter() - t0 >= min_sample:
            break
        loops *= 2
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(loops):
            run()
        best = min(best, (time.perf_counter() - t0) / loops)
    return best / calls


@dataclass
class Row:
    length: int
    build_ms: float
    kernel_us: float  # mean per monitoring step over the execution
    predictor_us: float
    ratio: float
    kernel_step0_us: float
    predictor_step0_us: float
    kernel_size_step0: int
    agree: bool


def measure(length: int, seed: int, min_sample: float, repeat: int) -> Row:
    task, plan = chain_rover(length, seed)
    states = noisy_execution(task, plan, seed)
    t0 = time.perf_counter()
    kernels = compute_kernels(task, plan)
    build = time.perf_counter() - t0
    steps = range(len(plan))
    agree = all(classify(kernels, states[i], i) is predict(task, plan, states[i], i).status for i in steps)

    def by_kernel() -> None:
        for i in steps:
            classify(kernels, states[i], i)

    def by_predictor() -> None:
        for i in steps:
            predict(task, plan, states[i], i)

    kernel = best_per_call(by_kernel, len(plan), min_sample, repeat)
    predictor = best_per_call(by_predictor, len(plan), min_sample, repeat)
    kernel0 = best_per_call(lambda: classify(kernels, states[0], 0), 1, min_sample, repeat)
    predictor0 = best_per_call(lambda: predict(task, plan, states[0], 0), 1, min_sample, repeat)
    return Row(
        length,
        build * 1e3,
        kernel * 1e6,
        predictor * 1e6,
        predictor / kernel,
        kernel0 * 1e6,
        predictor0 * 1e6,
        kernels.kernels[0].size(),
        agree,
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--lengths", type=int, nargs="+", default=[10, 20, 50, 100, 200], metavar="N")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--min-sample", type=float, default=0.2, metavar="S")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="shorter samples (about 10 s in all)")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args(argv)
    if args.quick:
        args.min_sample, args.repeat = 0.05, 3
    rows = [measure(n, args.seed, args.min_sample, args.repeat) for n in args.lengths]
    if args.json:
        doc = {"python": platform.python_version(), "rows": [asdict(r) for r in rows]}
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    else:
        print(f"kernel monitoring vs predictor, chain rover, Python {platform.python_version()}")
        print(
            f"{'steps':>5} {'build ms':>9} {'kernel µs/step':>15} {'predict µs/step':>16} {'ratio':>7}"
            f" {'kernel µs @0':>13} {'predict µs @0':>14} {'|K^0|':>6} agree"
        )
        for r in rows:
            print(
                f"{r.length:>5} {r.build_ms:>9.2f} {r.kernel_us:>15.2f} {r.predictor_us:>16.2f} {r.ratio:>6.1f}x"
                f" {r.kernel_step0_us:>13.2f} {r.predictor_step0_us:>14.2f} {r.kernel_size_step0:>6} {r.agree}"
            )
    verdicts = targets(rows)
    if not args.json:
        print("targets (PASS/FAIL in this run):")
        for line, _ in verdicts:
            print(f"  {line}")
    if not all(r.agree for r in rows):
        print("kernel and predictor disagree on some step", file=sys.stderr)
        return 1
    at50 = [r for r in rows if r.length == 50]
    if at50 and at50[0].ratio < TARGET_RATIO_AT_50:
        print(
            f"target missed: {at50[0].ratio:.1f}x at 50 steps (target {TARGET_RATIO_AT_50:g}x)",
            file=sys.stderr,
        )
        return 1
    return 0


def targets(rows: list[Row]) -> list[tuple[str, bool]]:
    """The PASS/FAIL lines: agreement, the 50-step ratio, flatness (per-step cost, longest vs shortest plan)."""

    def line(text: str, ok: bool) -> tuple[str, bool]:
        return f"{text}: {'PASS' if ok else 'FAIL'}", ok

    out = [line("kernel status equals the predictor's on every step", all(r.agree for r in rows))]
    at50 = [r for r in rows if r.length == 50]
    if at50:
        out.append(
            line(
                f"at 50 steps kernel monitoring at least {TARGET_RATIO_AT_50:g}x cheaper ({at50[0].ratio:.1f}x)",
                at50[0].ratio >= TARGET_RATIO_AT_50,
            )
        )
    if len(rows) > 1:
        short, long_ = min(rows, key=lambda r: r.length), max(rows, key=lambda r: r.length)
        growth = long_.kernel_us / short.kernel_us
        out.append(
            line(
                f"flat in the plan length: kernel cost per step at {long_.length} steps within"
                f" {FLAT_FACTOR:g}x of {short.length} steps ({growth:.2f}x; the predictor's"
                f" {long_.predictor_us / short.predictor_us:.1f}x)",
                growth <= FLAT_FACTOR,
            )
        )
    return out


if __name__ == "__main__":
    raise SystemExit(main())
