"""Benchmark: plan steps simulated per second, flexrr's predictor vs Unified Planning's simulator.

For every selected plan both simulators run the whole plan from the initial
state, checking every step's preconditions and the goal at the end:

* flexrr: ``predict(task, plan)`` on the grounded task;
* UP: ``UPSequentialSimulator.apply(state, action_instance)`` step by step
  (``apply`` evaluates the preconditions and returns ``None`` when a step is
  not applicable), then ``is_goal``.

Only the simulation is timed (parsing, grounding and binding are not), with
``time.perf_counter``: each sample runs the plan enough times to last at
least ``--min-sample`` seconds, and the best of ``--repeat`` samples counts.
One untimed warm-up run comes first (for UP it fills the cache of the ground
actions the plan uses, which flexrr builds at grounding). Both must agree that
the plan is valid, and the final states must match (every dynamic atom of
flexrr's task, every dynamic fluent within 1e-6); otherwise the run exits 1.

Plans: the ``--per-domain`` longest ``.solution`` plans of every
``trajectories/<domain>``, and greedy plans made by ``bench/ipc_plans.py``
(checked valid with flexrr) for the IPC-2002 zenotravel and driverlog
problems, which ship without plans.

Usage::

    .venv/bin/python bench/simulate.py            # full run (a few minutes)
    .venv/bin/python bench/simulate.py --quick    # small subset, under a minute
    .venv/bin/python bench/simulate.py --json     # machine-readable result on stdout

unified-planning is a bench-only dependency: ``.venv/bin/pip install -e '.[bench]'``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.lang.planfile import parse_plan_text
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, bind_plan
from flexrr.task.task import State, Task
from ipc_plans import GENERATORS, make_plan

TARGET_RATIO = 50.0
VALUE_TOLERANCE = 1e-6
DEFAULT_BENCHMARKS = Path(__file__).resolve().parents[2] / "shared" / "benchmarks"
IPC_DOMAINS = tuple(GENERATORS)  # the IPC-2002 folders bench/ipc_plans.py can make plans for


@dataclass
class Case:
    """One plan to simulate: where it comes from and its texts."""

    source: str  # "trajectories" | "ipc2002"
    domain: str
    problem: str
    domain_text: str
    problem_text: str
    plan_text: str


@dataclass
class Row:
    source: str
    domain: str
    problem: str
    steps: int
    flexrr_seconds: float  # best time of one whole simulation
    up_seconds: float
    up_first_run_seconds: float  # the warm-up run (UP grounds the plan's actions lazily)
    flexrr_steps_per_s: float
    up_steps_per_s: float
    ratio: float
    flexrr_status: str
    up_valid: bool
    final_states_agree: bool
    max_value_difference: float
    notes: list[str] = field(default_factory=list)

    @property
    def agree(self) -> bool:
        return self.flexrr_status == Status.VALID.value and self.up_valid and self.final_states_agree


# --------------------------------------------------------------------------- plan selection


def _plan_length(text: str) -> int:
    return sum(1 for line in text.splitlines() if line.split(";", 1)[0].strip())


def trajectory_cases(root: Path, per_domain: int, domains: Sequence[str] | None) -> list[Case]:
    cases: list[Case] = []
    for folder in sorted(p for p in (root / "trajectories").iterdir() if p.is_dir()):
        if domains and folder.name not in domains:
            continue
        domain_text = (folder / "domain.pddl").read_text()
        plans = []
        for solution in folder.glob("*.solution"):
            problem = solution.with_suffix(".pddl")
            if problem.exists():
                text = solution.read_text()
                plans.append((-_plan_length(text), solution.stem, problem, text))
        for _, stem, problem, text in sorted(plans)[:per_domain]:
            cases.append(Case("trajectories", folder.name, stem, domain_text, problem.read_text(), text))
    return cases


def _parse_numbers(spec: str) -> list[int]:
    """``"11-20"`` or ``"1,5,20"`` → the problem numbers."""
    out: list[int] = []
    for part in spec.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part:
            lo, hi = part.split("-", 1)
            out.extend(range(int(lo), int(hi) + 1))
        else:
            out.append(int(part))
    return out


def ipc_cases(
    root: Path, numbers: Sequence[int], domains: Sequence[str] | None
) -> tuple[list[Case], list[str]]:
    """Greedy plans for the IPC-2002 problems; also the problems skipped and why."""
    cases: list[Case] = []
    skipped: list[str] = []
    for name in IPC_DOMAINS:
        folder = root / name
        if (domains and name not in domains) or not folder.is_dir():
            continue
        domain_text = (folder / "domain.pddl").read_text()
        domain = domain_from_text(domain_text, str(folder / "domain.pddl"))
        for n in numbers:
            path = folder / f"p{n:02d}.pddl"
            if not path.exists():
                continue
            problem_text = path.read_text()
            task = ground(domain, problem_from_text(problem_text, domain, str(path)))
            plan_text, why = make_plan(name, task)
            if plan_text is None:
                skipped.append(f"{name}/{path.stem}: {why}")
                continue
            cases.append(Case("ipc2002", name, path.stem, domain_text, problem_text, plan_text))
    return cases, skipped


# --------------------------------------------------------------------------- timing


def best_time(run: Callable[[], object], repeat: int, min_sample: float) -> float:
    """Best time of one call of ``run``: best of ``repeat`` samples, each ≥ ``min_sample`` seconds."""
    number = 1
    while True:  # calibrate like timeit.autorange
        start = time.perf_counter()
        for _ in range(number):
            run()
        elapsed = time.perf_counter() - start
        if elapsed >= min_sample:
            break
        number = max(number * 2, int(number * min_sample / max(elapsed, 1e-9) * 1.1) + 1)
    best = elapsed / number
    for _ in range(repeat - 1):
        start = time.perf_counter()
        for _ in range(number):
            run()
        best = min(best, (time.perf_counter() - start) / number)
    return best


# --------------------------------------------------------------------------- Unified Planning side


def strip_metric(problem_text: str) -> str:
    """The problem without its ``(:metric ...)``: UP's reader rejects ``(total-time)``; simulation ignores it."""
    match = re.search(r"\(\s*:metric\b", problem_text, re.IGNORECASE)
    if not match:
        return problem_text
    depth = 0
    for i in range(match.start(), len(problem_text)):
        ch = problem_text[i]
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth == 0:
                return problem_text[: match.start()] + problem_text[i + 1 :]
    return problem_text


class UPRunner:
    """A UP problem, its plan's action instances and a sequential simulator over them."""

    def __init__(self, case: Case) -> None:
        from unified_planning.engines import UPSequentialSimulator
        from unified_planning.io import PDDLReader

        self.notes: list[str] = []
        reader = PDDLReader()
        problem_text = strip_metric(case.problem_text)
        if problem_text != case.problem_text:
            self.notes.append("metric removed for UP")
        domain_text = re.sub(r"\(\s*either\b[^()]*\)", "object", case.domain_text, flags=re.IGNORECASE)
        if domain_text != case.domain_text:
            self.notes.append("(either ...) types read as object by UP")
        self.problem = reader.parse_problem_string(domain_text, problem_text)
        self.actions = list(reader.parse_plan_string(self.problem, case.plan_text).actions)
        # UP's simulator refuses problems that leave numeric fluents undefined in the initial
        # state (satellite's slew_time); with the check off it runs as long as none is read.
        checked = "UNDEFINED_INITIAL_NUMERIC" not in self.problem.kind.features
        if not checked:
            self.notes.append("UP kind check off (undefined initial numeric)")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.simulator = UPSequentialSimulator(self.problem, error_on_failed_checks=checked)

    def run(self) -> tuple[Any, int | None, bool]:
        """Final state, index of the first inapplicable step (or None), goal reached."""
        simulator = self.simulator
        state = simulator.get_initial_state()
        for index, action in enumerate(self.actions):
            new_state = simulator.apply(state, action)
            if new_state is None:
                return state, index, False
            state = new_state
        return state, None, simulator.is_goal(state)

    def value(self, state: Any, ground_term: str) -> object:
        """The value of a flexrr ground term ``(name a b)`` in a UP state (None if undefined)."""
        name, *args = ground_term[1:-1].split()
        problem = self.problem
        expr = problem.fluent(name)(*(problem.object(a) for a in args))
        try:
            value = state.get_value(expr)
        except Exception:  # UP raises when a fluent has no value
            return None
        if value.is_bool_constant():
            return bool(value.bool_constant_value())
        return float(value.constant_value())


def compare_final(task: Task, final: State, up: UPRunner, up_state: Any) -> tuple[bool, float, list[str]]:
    """Do the final states agree on every dynamic atom and fluent of ``task``?"""
    problems: list[str] = []
    worst = 0.0
    for i, atom in enumerate(task.atoms):
        if (i in final.atoms) != bool(up.value(up_state, atom)):
            problems.append(f"atom {atom}")
    for fluent, mine in zip(task.fluents, final.values, strict=True):
        theirs = up.value(up_state, fluent)
        if math.isnan(mine) or theirs is None:
            if not (math.isnan(mine) and theirs is None):
                problems.append(f"{fluent} {mine} vs {theirs}")
            continue
        assert isinstance(theirs, float)
        diff = abs(mine - theirs)
        worst = max(worst, diff)
        if diff > VALUE_TOLERANCE:
            problems.append(f"{fluent} {mine} vs {theirs}")
    return not problems, worst, problems


# --------------------------------------------------------------------------- one case


def measure(case: Case, repeat: int, min_sample: float) -> Row:
    domain = domain_from_text(case.domain_text, f"{case.domain}/domain.pddl")
    problem = problem_from_text(case.problem_text, domain, f"{case.domain}/{case.problem}.pddl")
    task = ground(domain, problem)
    plan: Plan = bind_plan(task, parse_plan_text(case.plan_text, case.problem), case.problem)
    up = UPRunner(case)
    notes = list(up.notes)
    if len(up.actions) != len(plan):
        notes.append(f"UP read {len(up.actions)} steps")

    prediction = predict(task, plan)  # warm-up, and the result to check
    start = time.perf_counter()
    up_state, up_failed_at, up_goal = up.run()
    up_first = time.perf_counter() - start
    up_valid = up_failed_at is None and up_goal
    if up_failed_at is not None:
        notes.append(f"UP: step {up_failed_at} not applicable")
    elif not up_goal:
        notes.append("UP: goal not reached")
    if prediction.failure is not None:
        notes.append(f"flexrr: {prediction.failure.describe()}")
    agree, worst, diffs = compare_final(task, prediction.final_state, up, up_state)
    if diffs:
        notes.append("final states differ: " + "; ".join(diffs[:3]) + (" ..." if len(diffs) > 3 else ""))

    flexrr_seconds = best_time(lambda: predict(task, plan), repeat, min_sample)
    up_seconds = best_time(up.run, repeat, min_sample)
    steps = len(plan)
    return Row(
        source=case.source,
        domain=case.domain,
        problem=case.problem,
        steps=steps,
        flexrr_seconds=flexrr_seconds,
        up_seconds=up_seconds,
        up_first_run_seconds=up_first,
        flexrr_steps_per_s=steps / flexrr_seconds,
        up_steps_per_s=steps / up_seconds,
        ratio=up_seconds / flexrr_seconds,
        flexrr_status=prediction.status.value,
        up_valid=up_valid,
        final_states_agree=agree,
        max_value_difference=worst,
        notes=notes,
    )


# --------------------------------------------------------------------------- report


def geomean(values: Sequence[float]) -> float:
    return math.exp(sum(math.log(v) for v in values) / len(values)) if values else math.nan


def summary(rows: Sequence[Row]) -> dict[str, Any]:
    ratios = [r.ratio for r in rows]
    worst = min(rows, key=lambda r: r.ratio) if rows else None
    by_source = {}
    for source in sorted({r.source for r in rows}):
        sub = [r.ratio for r in rows if r.source == source]
        by_source[source] = {"plans": len(sub), "geomean_ratio": geomean(sub), "min_ratio": min(sub)}
    total_steps = sum(r.steps for r in rows)
    return {
        "plans": len(rows),
        "steps": total_steps,
        "geomean_ratio": geomean(ratios),
        "min_ratio": min(ratios) if ratios else math.nan,
        "min_ratio_plan": f"{worst.domain}/{worst.problem}" if worst else None,
        "max_ratio": max(ratios) if ratios else math.nan,
        "flexrr_steps_per_s_overall": total_steps / sum(r.flexrr_seconds for r in rows) if rows else math.nan,
        "up_steps_per_s_overall": total_steps / sum(r.up_seconds for r in rows) if rows else math.nan,
        "up_first_run_steps_per_s_overall": (
            total_steps / sum(r.up_first_run_seconds for r in rows) if rows else math.nan
        ),
        "by_source": by_source,
        "target_ratio": TARGET_RATIO,
        "target_met": bool(rows) and geomean(ratios) >= TARGET_RATIO,
        "min_ratio_meets_target": bool(rows) and min(ratios) >= TARGET_RATIO,
        "all_agree": all(r.agree for r in rows),
    }


def print_table(rows: Sequence[Row], info: dict[str, Any], out: Any = sys.stdout) -> None:
    header = ("domain", "problem", "steps", "flexrr steps/s", "UP steps/s", "ratio", "agree")
    body = [
        (
            r.domain,
            r.problem,
            str(r.steps),
            f"{r.flexrr_steps_per_s:,.0f}",
            f"{r.up_steps_per_s:,.0f}",
            f"{r.ratio:,.1f}x",
            "yes" if r.agree else "NO",
        )
        for r in rows
    ]
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(header)]
    right = {2, 3, 4, 5}

    def line(cells: Sequence[str]) -> str:
        return "  ".join(
            c.rjust(w) if i in right else c.ljust(w)
            for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    print(line(header), file=out)
    print("  ".join("-" * w for w in widths), file=out)
    source = None
    for r, b in zip(rows, body, strict=True):
        if source is not None and r.source != source:
            print(file=out)
        source = r.source
        print(line(b), file=out)
    s = info["summary"]
    print(file=out)
    for src, part in s["by_source"].items():
        print(
            f"{src}: {part['plans']} plans, geometric-mean ratio {part['geomean_ratio']:.1f}x, "
            f"min {part['min_ratio']:.1f}x",
            file=out,
        )
    print(
        f"all {s['plans']} plans ({s['steps']} steps): geometric-mean ratio {s['geomean_ratio']:.1f}x, "
        f"min {s['min_ratio']:.1f}x ({s['min_ratio_plan']}), max {s['max_ratio']:.1f}x",
        file=out,
    )
    print(
        f"overall: flexrr {s['flexrr_steps_per_s_overall']:,.0f} steps/s, "
        f"UP {s['up_steps_per_s_overall']:,.0f} steps/s "
        f"(UP's first, untimed run, which grounds the plan's actions: "
        f"{s['up_first_run_steps_per_s_overall']:,.0f} steps/s)",
        file=out,
    )
    verdict = "met" if s["target_met"] else "NOT met"
    print(
        f"target: flexrr >= {TARGET_RATIO:.0f}x faster than UP (geometric mean): {verdict}"
        + ("" if s["min_ratio_meets_target"] else " (some plans below it)"),
        file=out,
    )
    notes = [(r, n) for r in rows for n in r.notes]
    if notes or info["skipped"]:
        print(file=out)
        print("notes:", file=out)
        kinds: dict[str, dict[str, int]] = {}
        for r, n in notes:
            per_domain = kinds.setdefault(n, {})
            per_domain[r.domain] = per_domain.get(r.domain, 0) + 1
        for n, per_domain in kinds.items():
            where = ", ".join(f"{d} ({k})" for d, k in per_domain.items())
            count = sum(per_domain.values())
            print(f"  {n}: {count} plan{'s' if count != 1 else ''}: {where}", file=out)
        for s_ in info["skipped"]:
            print(f"  skipped {s_}", file=out)
    if not s["all_agree"]:
        print("\nERROR: flexrr and UP disagree on some plans (see 'agree' and the notes)", file=out)


def environment() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    def ver(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "?"

    return {
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "machine": platform.machine(),
        "flexrr": ver("flexrr"),
        "unified_planning": ver("unified-planning"),
    }


# --------------------------------------------------------------------------- main


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="bench/simulate.py",
        description=(
            "Plan steps simulated per second by flexrr's predictor and by Unified Planning's "
            "sequential simulator on the same plans, and their ratio (target: flexrr >= 50x faster). "
            "Needs unified-planning: pip install -e '.[bench]'."
        ),
    )
    add = parser.add_argument
    quick = "small subset (longest plan per trajectory domain, IPC p20s), fewer repeats; < 1 min"
    add("--quick", action="store_true", help=quick)
    add("--json", action="store_true", help="print the results as JSON on stdout (no table)")
    corpus = f"benchmark corpus folder (default: {DEFAULT_BENCHMARKS})"
    add("--benchmarks", type=Path, default=DEFAULT_BENCHMARKS, help=corpus)
    parser.add_argument(
        "--per-domain",
        type=int,
        default=None,
        help="longest trajectory plans per domain (default 3, --quick 1)",
    )
    parser.add_argument(
        "--ipc",
        default=None,
        metavar="NUMBERS",
        help="IPC-2002 problem numbers to make greedy plans for, e.g. 11-20 or 1,5,20; "
        "'none' to skip (default 11-20, --quick 20)",
    )
    parser.add_argument(
        "--domain",
        action="append",
        default=None,
        help="only this domain folder (repeatable), e.g. sailing or zenotravel-numeric",
    )
    parser.add_argument(
        "--repeat", type=int, default=None, help="timed samples per plan, best counts (default 7, --quick 3)"
    )
    parser.add_argument(
        "--min-sample",
        type=float,
        default=None,
        help="minimum seconds per sample; short plans loop (default 0.1, --quick 0.02)",
    )
    args = parser.parse_args(argv)
    if args.per_domain is None:
        args.per_domain = 1 if args.quick else 3
    if args.ipc is None:
        args.ipc = "20" if args.quick else "11-20"
    if args.repeat is None:
        args.repeat = 3 if args.quick else 7
    if args.min_sample is None:
        args.min_sample = 0.02 if args.quick else 0.1
    if args.repeat < 1 or args.per_domain < 0 or args.min_sample <= 0:
        parser.error("--repeat must be >= 1, --per-domain >= 0, --min-sample > 0")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        import unified_planning
        from unified_planning.shortcuts import get_environment
    except ImportError:
        print(
            "bench/simulate.py needs unified-planning, which is not installed.\n"
            "Install the bench extra:  .venv/bin/pip install -e '.[bench]'   (from the project root)",
            file=sys.stderr,
        )
        return 2
    del unified_planning
    get_environment().credits_stream = None
    root: Path = args.benchmarks
    if not (root / "trajectories").is_dir():
        print(f"bench/simulate.py: no trajectories/ folder in {root} (see --benchmarks)", file=sys.stderr)
        return 2

    cases = trajectory_cases(root, args.per_domain, args.domain)
    numbers = [] if args.ipc.strip().lower() == "none" else _parse_numbers(args.ipc)
    more, skipped = ipc_cases(root, numbers, args.domain)
    cases += more
    if not cases:
        print("bench/simulate.py: no plans selected", file=sys.stderr)
        return 2

    rows: list[Row] = []
    progress = not args.json and sys.stderr.isatty()
    started = time.perf_counter()
    for k, case in enumerate(cases, start=1):
        if progress:
            print(
                f"[{k}/{len(cases)}] {case.domain}/{case.problem} ...", end="\r", file=sys.stderr, flush=True
            )
        rows.append(measure(case, args.repeat, args.min_sample))
    if progress:
        print(" " * 70, end="\r", file=sys.stderr)
    info: dict[str, Any] = {
        "summary": summary(rows),
        "skipped": skipped,
        "settings": {
            "quick": args.quick,
            "per_domain": args.per_domain,
            "ipc": args.ipc,
            "repeat": args.repeat,
            "min_sample_s": args.min_sample,
            "wall_time_s": round(time.perf_counter() - started, 2),
            "cpus": os.cpu_count(),
        },
        "environment": environment(),
    }
    if args.json:
        json.dump({**info, "rows": [{**asdict(r), "agree": r.agree} for r in rows]}, sys.stdout, indent=2)
        print()
    else:
        print_table(rows, info)
        st = info["settings"]
        print(
            f"\n{len(rows)} plans in {st['wall_time_s']} s; best of {st['repeat']} samples of >= "
            f"{st['min_sample_s']} s each; {info['environment']['implementation']} "
            f"{info['environment']['python']}, unified-planning {info['environment']['unified_planning']}"
        )
    return 0 if info["summary"]["all_agree"] else 1


if __name__ == "__main__":
    sys.exit(main())
