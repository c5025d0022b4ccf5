"""Load every domain of a PDDL dataset with its first problem: does flexrr read the field's PDDL 2.1?

For each ``DATASET/*/domain.pddl`` with ``instances/pfile1.pddl`` (the layout of the IPC-2023
numeric dataset, github ipc2023-numeric/ipc2023-dataset) the domain and problem are parsed,
checked and ground; the table says what compound constructs survive grounding (disjunctive
preconditions and goals, conditional effects) and how many warnings the files gave. With
``--plan DOMAIN`` that domain's first problem is also planned and the plan validated. Usage::

    .venv/bin/python bench/adl_corpus.py                       # ../ipc2023
    .venv/bin/python bench/adl_corpus.py /path/to/ipc2023-dataset --plan block-grouping

Exit 0 when every domain loads (and the plan, if asked for, is valid), else 1.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from flexrr.errors import InputError
from flexrr.lang.load import load_domain, load_problem
from flexrr.plan.planner import PlanStatus, plan
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.task import Task

DEFAULT = Path(__file__).resolve().parents[2] / "ipc2023"


def _load(domain: Path) -> tuple[Task, int]:
    dom = load_domain(domain)
    prob = load_problem(domain.parent / "instances" / "pfile1.pddl", dom)
    return ground(dom, prob), len(dom.warnings) + len(prob.warnings)


def _row(domain: Path) -> tuple[bool, str]:
    name = domain.parent.name
    t0 = time.perf_counter()
    try:
        task, warnings = _load(domain)
    except InputError as exc:
        return False, f"FAIL {name:20s} {exc}"
    clauses = sum(len(a.clauses) for a in task.actions)
    conditional = sum(len(a.conditional) for a in task.actions)
    return True, (
        f"ok   {name:20s} actions {len(task.actions):6d}  precondition clauses {clauses:5d}  "
        f"goal clauses {len(task.goal.clauses):4d}  conditional effects {conditional:5d}  "
        f"warnings {warnings}  {time.perf_counter() - t0:.2f}s"
    )


def _plan(dataset: Path, name: str, budget: float) -> bool:
    task, _ = _load(dataset / name / "domain.pddl")
    result = plan(task, timeout_s=budget)
    valid = result.status is PlanStatus.SOLVED and predict(task, result.plan).status is Status.VALID
    print(
        f"plan {name} pfile1: {result.status.value}, {len(result.plan)} steps, {result.time_s:.2f}s, "
        f"{'valid' if valid else 'NOT valid'} by the predictor"
    )
    return valid


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", nargs="?", type=Path, default=DEFAULT, help="the dataset's root folder")
    parser.add_argument("--plan", metavar="DOMAIN", help="also plan and validate this domain's pfile1")
    parser.add_argument("--budget", type=float, default=60.0, help="planning budget in seconds (default 60)")
    args = parser.parse_args(argv)
    domains = [
        d
        for d in sorted(args.dataset.glob("*/domain.pddl"))
        if (d.parent / "instances" / "pfile1.pddl").is_file()
    ]
    if not domains:
        print(f"no DOMAIN/domain.pddl with instances/pfile1.pddl under {args.dataset}", file=sys.stderr)
        return 1
    results = [_row(d) for d in domains]
    for _, line in results:
        print(line)
    loaded = sum(ok for ok, _ in results)
    print(f"{loaded}/{len(results)} domains load")
    ok = loaded == len(results)
    if args.plan:
        ok = _plan(args.dataset, args.plan, args.budget) and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
