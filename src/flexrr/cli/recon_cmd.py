"""``flexrr reconfigure``: solve the DMAP of a partially valid plan from an observed state."""

from __future__ import annotations

import argparse
import gc
import json
import sys
from typing import Any

from rich.console import Console
from rich.table import Table

from flexrr.cli.common import add_task_arguments, command_deadline, installed, need_backend
from flexrr.deadline import Deadline, OutOfTime, alarm, seconds
from flexrr.errors import UsageError
from flexrr.lang.expression import parse_expression
from flexrr.recon.backends import BACKEND_NAMES, DEFAULT_BACKEND
from flexrr.recon.reconfigure import reconfigure
from flexrr.recon.result import Answer, ReconResult
from flexrr.task.ground import compile_expression
from flexrr.task.plan import Plan, plan_text

EXIT = {Answer.RECONFIGURED: 0, Answer.ALREADY_VALID: 0}
#: The alarm that stops ReCon rings this fraction of the budget after its deadline (half the 10 % a
#: budget may be exceeded by, bench/budgets.py).
GRACE = 0.05


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "reconfigure",
        help="find new modalities for the rest of a partially valid plan (ReCon)",
        description="Solve the Dynamic Modality Allocation Problem (thesis Def. 11, Ch. 5): new modalities "
        "for steps I.. so that the plan is valid again from the observed state. By default the answer "
        "changes as few modalities as possible. Exit 0 reconfigured or already valid, 1 infeasible, invalid "
        "or timeout, 2 bad input.",
    )
    add_task_arguments(
        p,
        state_help="observed state (JSON) before step I (default: the initial state; needed for I > 0)",
        tolerance=False,
    )
    p.add_argument(
        "--step",
        type=int,
        default=0,
        metavar="I",
        help="index of the next step to execute (default 0; > 0 needs --state)",
    )
    p.add_argument(
        "--backend",
        choices=BACKEND_NAMES,
        default=DEFAULT_BACKEND,
        help=f"constraint backend (default {DEFAULT_BACKEND})",
    )
    p.add_argument(
        "--timeout", type=seconds, default=30.0, metavar="S", help="time budget in seconds (default 30)"
    )
    goal = p.add_mutually_exclusive_group()
    goal.add_argument(
        "--minimize",
        metavar="EXPR",
        help="minimise a numeric expression over the final state, e.g. '(comm_cost)'",
    )
    goal.add_argument("--maximize", metavar="EXPR", help="maximise a numeric expression over the final state")
    p.add_argument(
        "--any", action="store_true", help="take the first reconfiguration found (the thesis' behaviour)"
    )
    p.add_argument(
        "--most-slack",
        action="store_true",
        help="of the fewest-change reconfigurations, take the one leaving the goals the most room (MILP: the "
        "[milp] extra)",
    )
    p.add_argument(
        "--reserve",
        type=float,
        default=0.0,
        metavar="F",
        help="first try to leave every numeric goal a reserve of F × the root-sum-square of the changes the "
        "rest of the plan makes to it (default 0)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_reconfigure)


def cmd_reconfigure(args: argparse.Namespace) -> int:
    need_backend(args.backend)
    if args.most_slack:  # the tie-break bounds the number of changes: the MILP does it
        installed("milp", "highspy")  # imported inside the budget, as the backends' solvers
    deadline = command_deadline(args.timeout)  # the budget covers the whole command from here
    if args.step != 0 and args.state is None:
        raise UsageError(
            f"--step {args.step} needs --state, the state observed before step {args.step} "
            "(without --state, ReCon starts from the initial state at step 0)"
        )
    if not 0 <= args.reserve <= 10:
        raise UsageError("--reserve must be between 0 and 10")
    try:
        result, plan = _reconfigure(args, deadline)
    except OutOfTime:
        result, plan = ReconResult(Answer.TIMEOUT, None, args.backend, detail="the budget ran out"), None
    if args.json:
        sys.stdout.write(json.dumps(result_json(result), indent=2) + "\n")
    else:
        show(result, plan, args.step)
    return EXIT.get(result.status, 1)


def _reconfigure(args: argparse.Namespace, deadline: Deadline) -> tuple[ReconResult, Plan]:
    """Load the files and reconfigure, all by ``deadline``: (ReCon's answer, the plan it started from)."""
    from flexrr.loading import load_plan, load_task

    with alarm(deadline):  # the backstop for what cannot check the clock (parsing one large file)
        loaded = load_task(args.domain, args.problem, args.state, strict=args.strict, deadline=deadline)
        for warning in loaded.warnings:
            print(warning, file=sys.stderr)
        task, state = loaded.task, loaded.state
        plan, _, _ = load_plan(task, args.domain, args.plan)
    gc.freeze()  # the task lives as long as the command: no full collection of it inside the budget
    if not 0 <= args.step <= len(plan):
        raise UsageError(f"--step {args.step} is outside the plan (0..{len(plan)})")
    objective = None
    text = args.minimize or args.maximize
    if text is not None:
        direction = "minimize" if args.minimize else "maximize"
        expr = parse_expression(text, task.domain, task.problem, where=f"--{direction}")
        try:
            objective = (direction, compile_expression(task, expr), text)
        except ValueError as exc:
            raise UsageError(f"--{direction} {text}: {exc}") from None
    try:
        # the backstop for what cannot check the clock (a solver's import on a loaded machine), a little
        # after the deadline so that an answer found by then can still be checked and returned
        with alarm(deadline, grace_s=GRACE * args.timeout):
            result = reconfigure(
                task,
                plan,
                args.step,
                state,
                backend=args.backend,
                timeout_s=deadline,
                minimal_change=not args.any,
                objective=objective,
                most_slack=args.most_slack,
                reserve=args.reserve,
            )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return result, plan


def result_json(result: ReconResult) -> dict[str, Any]:
    return {
        "answer": result.status.value,
        "plan": plan_text(result.plan) if result.plan is not None else None,
        "changed": result.changed,
        "optimal": result.optimal,
        "objective": result.objective_value,
        "conflict": list(result.conflict),
        "backend": result.backend,
        "detail": result.detail,
        "stats": result.stats,
    }


def show(result: ReconResult, plan: Any, step: int) -> None:
    console = Console(highlight=False, soft_wrap=True)
    colour = "green" if result.status in EXIT else "red"
    console.print(f"ReCon answer: [bold {colour}]{result.status.value}[/] (backend {result.backend})")
    if result.detail:
        console.print(f"  {result.detail}")
    if result.status is Answer.RECONFIGURED and result.plan is not None:
        proof = {True: "proven", False: "not proven (budget ran out)", None: "not asked"}[result.optimal]
        console.print(f"  {result.changed} modality change(s); optimality {proof}")
        if result.objective_value is not None:
            console.print(f"  objective value {result.objective_value:g}")
        table = Table(title_justify="left")
        table.add_column("#", justify="right")
        table.add_column("action")
        table.add_column("modality")
        for k, (old, new) in enumerate(zip(plan, result.plan, strict=True)):
            label = "exec" if k < step else new.modality.name
            if k >= step and old.modality.name != new.modality.name:
                label = f"[bold yellow]{old.modality.name} → {new.modality.name}[/]"
            table.add_row(str(k), new.action.name, label)
        console.print(table)
    if result.conflict:
        console.print("  constraints in conflict:")
        for c in result.conflict:
            console.print(f"    {c}")
    if result.stats:
        s = result.stats
        console.print(
            f"  model: {s.get('modality_variables', 0)} modality and {s.get('numeric_variables', 0)} numeric "
            f"variables, {s.get('constraints', 0)} constraints; {s.get('invariant_fluents', 0)} invariant "
            f"fluents and {s.get('pruned_modalities', 0)} pruned modalities; build {s.get('build_s', 0):.4f}s, "
            f"update {s.get('update_s', 0):.4f}s, solve {s.get('solve_s', 0):.4f}s"
        )
