"""``flexrr validate``: predict and classify a plan (Def. 10 of the thesis)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from flexrr.cli.common import EXIT_NO, EXIT_OK, add_task_arguments, load_plan, load_task, out
from flexrr.errors import InputError, UsageError
from flexrr.lang.parse import section_position
from flexrr.lang.planfile import PlanLine
from flexrr.simulate.predict import Prediction, Status, goal_fluents, predict
from flexrr.task.plan import Plan
from flexrr.task.stateio import state_to_json
from flexrr.task.task import State, Task


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "validate",
        help="predict and classify a plan (valid / partially valid / invalid)",
        description="Simulate PLAN from the initial state (or --state) and classify it "
        "as in Def. 10 of the thesis. Exit 0 valid, 1 not valid, 2 bad input.",
    )
    add_task_arguments(p)
    p.add_argument(
        "--from-step",
        type=int,
        default=0,
        metavar="I",
        help="index of the next step to execute (the state is observed before it); default 0",
    )
    p.add_argument(
        "--trace", action="store_true", help="include the state before the first and after each step"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_validate)


def _number(value: float | None) -> str:
    if value is None:
        return "undefined"
    return f"{value:.10g}"  # enough digits that a shortfall (1155.9996 against > 1156) shows


# ---------------------------------------------------------------- validate


def _check_undefined_input(
    prediction: Prediction, start_state: State, task: Task, lines: list[PlanLine], plan_path: str, source: str
) -> Prediction:
    """The prediction, made ``invalid`` when a plan step reads a fluent the input never defined.

    No modality can give such a step a value to read (PDDL 2.1: the step cannot run), so the plan is
    not valid (exit 1, with the failure). A goal that reads a fluent nothing defines is bad input (exit 2).
    """
    from dataclasses import replace

    for reason in task.goal.blocked:  # a static fluent the goal reads is undefined
        if reason.endswith("which is undefined"):
            raise InputError(source, *section_position(source, "goal"), f"the goal: {reason} in {source}")
    failure = prediction.failure
    if failure is None or failure.kind != "undefined" or not failure.undefined:
        return prediction
    never = [f for f in failure.undefined if task.value(start_state, f) is None]
    if not never:
        return prediction
    if failure.step is None:
        raise InputError(
            source,
            *section_position(source, "goal"),
            f"the goal reads {', '.join(never)}, which {source} leaves undefined",
        )
    return replace(prediction, status=Status.INVALID, failure=replace(failure, undefined=tuple(never)))


def cmd_validate(args: argparse.Namespace) -> int:
    task, state, source = load_task(args.domain, args.problem, args.state, args.tolerance, args.strict)
    plan, lines, plan_path = load_plan(task, args.domain, args.plan)
    if not 0 <= args.from_step <= len(plan):
        raise UsageError(f"--from-step {args.from_step} is outside the plan (0..{len(plan)})")
    prediction = predict(task, plan, state, args.from_step, trace=args.trace)
    prediction = _check_undefined_input(prediction, state, task, lines, plan_path, source)
    if args.json:
        doc: dict[str, Any] = {
            "status": prediction.status.value,
            "failure": prediction.failure.as_json() if prediction.failure else None,
            "final_state": state_to_json(task, prediction.final_state),
        }
        if args.trace:
            assert prediction.trace is not None
            doc["trace"] = [state_to_json(task, s) for s in prediction.trace]
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    else:
        _show_prediction(task, plan, prediction, args.trace)
    return EXIT_OK if prediction.status is Status.VALID else EXIT_NO


def _show_prediction(task: Task, plan: Plan, prediction: Prediction, trace: bool) -> None:
    from rich.table import Table  # here, so that --json does not import rich

    console = out()
    colour = {"valid": "green", "partially-valid": "yellow", "invalid": "red"}[prediction.status.value]
    remaining = len(plan) - prediction.start
    console.print(
        f"Plan is [bold {colour}]{prediction.status.value}[/] "
        f"({remaining} step(s) simulated from step {prediction.start})"
    )
    if prediction.failure is not None:
        console.print(f"  {prediction.failure.describe()}")
    table = Table(title="Predicted final values of the goal's fluents", title_justify="left")
    table.add_column("fluent")
    table.add_column("value", justify="right")
    for name in goal_fluents(task):
        table.add_row(name, _number(task.value(prediction.final_state, name)))
    if table.row_count:
        console.print(table)
    if trace and prediction.trace is not None:
        steps = Table(title="Trace", title_justify="left")
        steps.add_column("#", justify="right")
        steps.add_column("after")
        for name in goal_fluents(task):
            steps.add_column(name, justify="right")
        for k, s in enumerate(prediction.trace):
            label = "start" if k == 0 else plan[prediction.start + k - 1].text()
            steps.add_row(
                str(prediction.start + k), label, *(_number(task.value(s, f)) for f in goal_fluents(task))
            )
        console.print(steps)
