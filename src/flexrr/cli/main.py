"""The ``flexrr`` command line: one sub-command per job, errors as ``file:line:column``.

Exit status: 0 success (for ``validate``: the plan is valid), 1 a negative
answer (the plan is not valid), 2 bad input or usage.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from flexrr import __version__, domains
from flexrr import loading as front_door
from flexrr.cli import (
    acts_cmd,
    bench_cmd,
    figures_cmd,
    generate_cmd,
    kernel_cmd,
    plan_cmd,
    recon_cmd,
    report_cmd,
    run_cmd,
    terrain_cmd,
)
from flexrr.cli import args as cli_args
from flexrr.errors import FlexrrError, InputError, UsageError
from flexrr.lang.flatten import compact, flatten
from flexrr.lang.load import load_domain
from flexrr.lang.parse import section_position
from flexrr.lang.planfile import PlanLine
from flexrr.lang.write import write_mma_domain, write_pddl_domain
from flexrr.simulate.predict import Prediction, Status, goal_fluents, predict
from flexrr.task.plan import Plan
from flexrr.task.stateio import (
    state_to_json,
)
from flexrr.task.task import DEFAULT_TOLERANCE, State, Task

EXIT_OK, EXIT_NO, EXIT_INPUT = 0, 1, 2


def _out() -> Console:
    return Console(highlight=False, soft_wrap=True)


def _write(text: str, output: str | None) -> None:
    if output is None or output == "-":
        sys.stdout.write(text)
        return
    try:
        Path(output).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot write {output}: {exc.strerror}") from None


# ---------------------------------------------------------------- loading


def load_task(
    domain_arg: str,
    problem_arg: str,
    state_arg: str | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    strict: bool = False,
) -> tuple[Task, State, str]:
    """Load and ground a domain and problem (:func:`flexrr.loading.load_task`) for a command.

    Returns the task, the state to start from, and the path the state came from;
    warnings (a state without the problem's static facts) go to stderr.
    """
    loaded = front_door.load_task(domain_arg, problem_arg, state_arg, tolerance, strict)
    for warning in loaded.warnings:
        print(warning, file=sys.stderr)
    return loaded.task, loaded.state, loaded.source


def load_plan(task: Task, domain_arg: str, plan_arg: str) -> tuple[Plan, list[PlanLine], str]:
    plan, lines, path = front_door.load_plan(task, domain_arg, plan_arg)
    return plan, list(lines), path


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
    console = _out()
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


# ---------------------------------------------------------------- flatten / compact / domains


def cmd_flatten(args: argparse.Namespace) -> int:
    domain = load_domain(domains.resolve_domain(args.domain))
    try:
        flat, fmap = flatten(domain)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _write(write_pddl_domain(flat), args.output)
    if args.map:
        _write(json.dumps(fmap.as_dict(), indent=2) + "\n", args.map)
    return EXIT_OK


def cmd_compact(args: argparse.Namespace) -> int:
    domain = load_domain(domains.resolve_domain(args.domain))
    try:
        mma = compact(domain)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _write(write_mma_domain(mma), args.output)
    return EXIT_OK


def cmd_domains(args: argparse.Namespace) -> int:
    if args.json:
        doc = {
            name: {
                "domain": str(domains.root() / name / "domain.pddl"),
                "files": [str(p) for p in domains.files(name)],
            }
            for name in domains.shipped()
        }
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
        return EXIT_OK
    table = Table(
        title="Shipped domains (use the name as DOMAIN, the file stem as PROBLEM/PLAN/STATE)",
        title_justify="left",
    )
    table.add_column("domain")
    table.add_column("problems")
    table.add_column("plans")
    table.add_column("states")
    table.add_column("events")
    for name in domains.shipped():
        fs = domains.files(name)
        events = [p for p in fs if p.name.endswith(".events.json")]
        states = [p for p in fs if p.suffix == ".json" and p not in events]
        table.add_row(
            name,
            " ".join(p.stem for p in fs if p.suffix == ".pddl"),
            " ".join(p.stem for p in fs if p.suffix == ".plan"),
            " ".join(p.stem for p in states),
            " ".join(p.name.removesuffix(".events.json") for p in events),
        )
    _out().print(table)
    _out().print(f"folder: {domains.root()}")
    return EXIT_OK


# ---------------------------------------------------------------- parser


def build_parser() -> cli_args.Parser:
    parser = cli_args.Parser(
        prog="flexrr",
        description="Robust execution of plans that consume continuous resources (MMA-PDDL).",
        epilog="Exit status: 0 success, 1 negative answer (e.g. plan not valid), 2 bad input or usage.",
    )
    parser.add_argument("--version", action="version", version=f"flexrr {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser(
        "validate",
        help="predict and classify a plan (valid / partially valid / invalid)",
        description="Simulate PLAN from the initial state (or --state) and classify it "
        "as in Def. 10 of the thesis. Exit 0 valid, 1 not valid, 2 bad input.",
    )
    p.add_argument("domain", help="domain file, or a shipped domain name (see 'flexrr domains')")
    p.add_argument("problem", help="problem file (or a shipped problem's name)")
    p.add_argument("plan", help="plan file: one '(action args) @modality' per line")
    p.add_argument("--state", help="observed state (JSON) to simulate from instead of the initial state")
    p.add_argument(
        "--strict", action="store_true", help="refuse a --state that lacks the problem's static facts"
    )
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
    p.add_argument(
        "--tolerance",
        type=cli_args.number(low=0),
        default=DEFAULT_TOLERANCE,
        help=f"tolerance of numeric comparisons (default {DEFAULT_TOLERANCE:g})",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser(
        "flatten",
        help="write an MMA domain as plain PDDL 2.1 (one action per modality)",
        description="Flatten (Fig. 3.2): each modality becomes an action named ACTION_MODALITY.",
    )
    p.add_argument("domain", help="domain file or shipped domain name")
    p.add_argument("-o", "--output", help="output file (default: standard output)")
    p.add_argument(
        "--map", metavar="FILE", help="also write the flattened-name → (action, modality) map as JSON"
    )
    p.set_defaults(func=cmd_flatten)

    p = sub.add_parser(
        "compact",
        help="group plain actions into multi-modality actions",
        description="Compact (Fig. 3.2): actions with the same parameters and the same "
        "propositional preconditions and effects become one MMA.",
    )
    p.add_argument("domain", help="plain PDDL 2.1 domain file")
    p.add_argument("-o", "--output", help="output file (default: standard output)")
    p.set_defaults(func=cmd_compact)

    recon_cmd.add_parser(sub)
    plan_cmd.add_parser(sub)
    run_cmd.add_parsers(sub)
    kernel_cmd.add_parser(sub)
    bench_cmd.add_parser(sub)
    figures_cmd.add_parser(sub)
    generate_cmd.add_parser(sub)
    terrain_cmd.add_parser(sub)
    acts_cmd.add_parser(sub)
    report_cmd.add_parser(sub)

    p = sub.add_parser("domains", help="list the shipped domains, problems, plans and states")
    p.add_argument("--json", action="store_true", help="print paths as JSON")
    p.set_defaults(func=cmd_domains)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = cli_args.parse(parser, argv)
    except SystemExit as exc:  # usage errors (2), --help and --version (0): a status, not an exception
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    as_json = bool(getattr(args, "json", False))
    try:
        code: int = args.func(args)
        return code
    except InputError as exc:  # one line, whatever the message echoes from the file
        message = _printable(str(exc))
        print(message, file=sys.stderr)
        if as_json:
            cli_args.json_error(_printable(exc.message), exc.path, exc.line, exc.column)
        return EXIT_INPUT
    except FlexrrError as exc:
        print(f"flexrr: error: {_printable(str(exc))}", file=sys.stderr)
        if as_json:
            cli_args.json_error(_printable(str(exc)))
        return EXIT_INPUT
    except RecursionError:
        print("flexrr: error: input nested too deeply", file=sys.stderr)
        if as_json:
            cli_args.json_error("input nested too deeply")
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("flexrr: interrupted", file=sys.stderr)
        return 130


def _printable(text: str) -> str:
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


if __name__ == "__main__":
    raise SystemExit(main())
