"""``flexrr plan``: solve the MMPP from the initial or an observed state."""

from __future__ import annotations

import argparse
import gc
import json
import sys
from typing import Any

from rich.console import Console

from flexrr.cli.common import command_deadline
from flexrr.deadline import Deadline, OutOfTime, alarm, seconds
from flexrr.errors import UsageError
from flexrr.plan.planner import SEARCHES, PlanResult, PlanStatus
from flexrr.plan.registry import PLANNER_NAMES, Planner, make_planner
from flexrr.simulate.predict import Status, predict
from flexrr.task.plan import ipc_plan_text, plan_text


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "plan",
        help="find a plan with modalities (the MMPP) from the initial or an observed state",
        description="Plan from the problem's initial state (or --state) to its goal. The built-in planner "
        "is a greedy best-first search with a numeric relaxation heuristic and helpful actions; 'enhsp' runs "
        "ENHSP's jar (shipped by up-enhsp: needs Java and 'pip install flexrr[enhsp]'); 'cmd' runs any planner "
        "given as a command template. Exit 0 solved, 1 unsolvable or timeout, 2 bad input.",
    )
    p.add_argument("domain", help="domain file or shipped domain name")
    p.add_argument("problem", help="problem file (or shipped problem name)")
    p.add_argument("--state", help="observed state (JSON) to plan from")
    p.add_argument(
        "--planner", choices=PLANNER_NAMES, default="builtin", help="which planner (default builtin)"
    )
    p.add_argument("--search", choices=SEARCHES, default="gbfs", help="built-in search (default gbfs)")
    p.add_argument(
        "--planner-cmd",
        metavar="TEMPLATE",
        help="for --planner cmd: e.g. 'enhsp -o {domain} -f {problem}' ({plan}: a file it writes)",
    )
    p.add_argument(
        "--timeout", type=seconds, default=60.0, metavar="S", help="time budget in seconds (default 60)"
    )
    p.add_argument("-o", "--output", metavar="PLAN", help="also write the plan to this file")
    p.add_argument(
        "--ipc",
        action="store_true",
        help="write the plan in the IPC/VAL form: flattened names such as (drive_cruise r1 a b), no @modality",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_plan)


def cmd_plan(args: argparse.Namespace) -> int:
    deadline = command_deadline(args.timeout)  # the budget covers the whole command from here
    err = Console(stderr=True, highlight=False)

    def progress(expanded: int, best_h: float) -> None:
        err.print(f"[dim]expanded {expanded:>8}  best h {best_h:g}[/]")

    try:
        planner = make_planner(
            args.planner,
            search=args.search,
            command=args.planner_cmd,
            progress=None if args.quiet or args.json else progress,
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    result, valid = _solve(args, planner, deadline)
    text = ipc_plan_text(result.plan) if args.ipc else plan_text(result.plan)
    if args.output and result.status is PlanStatus.SOLVED:
        try:
            with open(args.output, "w", encoding="utf-8") as fh:
                fh.write(text)
        except OSError as exc:
            raise UsageError(f"cannot write {args.output}: {exc.strerror}") from None
    if args.json:
        doc = {
            "status": result.status.value,
            "plan": text,
            "length": len(result.plan),
            "expanded": result.expanded,
            "time_s": result.time_s,
            "planner": result.planner,
            "valid": valid,
            "detail": result.detail,
        }
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    else:
        out = Console(highlight=False, soft_wrap=True)
        if result.status is PlanStatus.SOLVED:
            out.print(
                f"; {result.planner}: {len(result.plan)} steps, {result.expanded} expanded, "
                f"{result.time_s:.3f}s, {'valid' if valid else 'NOT valid'} by the predictor"
            )
            sys.stdout.write(text)
        else:
            out.print(
                f"{result.planner}: {result.status.value}" + (f" ({result.detail})" if result.detail else "")
            )
    return 0 if result.status is PlanStatus.SOLVED and valid else 1


def _solve(args: argparse.Namespace, planner: Planner, deadline: Deadline) -> tuple[PlanResult, bool | None]:
    """Load, plan and check the plan within ``deadline``: (result, valid by the predictor when solved)."""
    from flexrr.loading import load_task

    try:
        with alarm(deadline):  # the backstop for what cannot check the clock (parsing one large file)
            loaded = load_task(args.domain, args.problem, args.state, deadline=deadline)
            for warning in loaded.warnings:
                print(warning, file=sys.stderr)
        gc.freeze()  # the task lives as long as the command: no full collection of it inside the budget
        result = planner.solve(loaded.task, loaded.state, loaded.task.goal, deadline)  # checks it itself
        if result.status is not PlanStatus.SOLVED:
            return result, None
        deadline.check()
        return result, predict(loaded.task, result.plan, loaded.state).status is Status.VALID
    except OutOfTime:
        return PlanResult(PlanStatus.TIMEOUT, (), planner.name, detail="the budget ran out"), None
