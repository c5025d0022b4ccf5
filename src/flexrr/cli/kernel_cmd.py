"""``flexrr kernel``: the kernels of a plan (Ch. 8), or an observed state checked against one.

Without ``--state`` every kernel K⁰ … Kⁿ is printed in the thesis' notation
(``(power r1) > 12``). With ``--state S.json --step I`` the command says
whether S satisfies Kᴵ (Prop. 5: the plan from step I reaches the goal from
S), which conditions fail, the plan's status by Def. 17, and the safe
execution modalities of step I (Def. 18). Exit 0 when the state satisfies
the kernel (or without ``--state``), 1 when it does not, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from rich.console import Console
from rich.markup import escape

from flexrr.cli.common import add_task_arguments
from flexrr.errors import UsageError
from flexrr.kernel.kernel import Comparison, Kernel, KernelSet
from flexrr.kernel.monitor import KernelCheck, check
from flexrr.kernel.notation import comparison, expression, kernel_lines, lhs_value, number
from flexrr.kernel.regress import compute_kernels
from flexrr.kernel.safe import safe_modalities
from flexrr.task.task import GroundModality, State, Task

EXIT_OK, EXIT_NO = 0, 1


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "kernel",
        help="print the kernels of a plan, or check an observed state against one (Ch. 8)",
        description="Compute the kernels K^0 … K^n of PLAN with its modalities (thesis Alg. 6-8): K^i is the "
        "condition on the state before step i under which the rest of the plan reaches the goal (Prop. 5). "
        "With --state and --step I: whether the state satisfies K^I, which conditions fail, the plan's status "
        "(Def. 17) and the safe execution modalities of step I (Def. 18). Exit 0 when the state satisfies the "
        "kernel (or without --state), 1 when it does not, 2 bad input.",
    )
    add_task_arguments(p, state_help="observed state (JSON) taken before step I")
    p.add_argument(
        "--step", type=int, metavar="I", help="index of the next step to execute (needs --state; default 0)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_kernel)


def cmd_kernel(args: argparse.Namespace) -> int:
    from flexrr.cli.common import load_plan, load_task

    if args.step is not None and args.state is None:
        raise UsageError("--step needs --state (the state observed before that step)")
    if not args.tolerance >= 0:
        raise UsageError("--tolerance must be a non-negative number")
    task, state, source = load_task(args.domain, args.problem, args.state, args.tolerance, args.strict)
    plan, _, _ = load_plan(task, args.domain, args.plan)
    step = 0 if args.step is None else args.step
    if not 0 <= step <= len(plan):
        raise UsageError(f"--step {step} is outside the plan (0..{len(plan)})")
    kernels = compute_kernels(task, plan)
    report: KernelCheck | None = None
    safe: tuple[GroundModality, ...] = ()
    if args.state is not None:
        report = check(kernels, state, step)
        if step < len(plan):
            safe = safe_modalities(kernels, state, step)
    if args.json:
        doc: dict[str, Any] = {
            "plan_length": len(plan),
            "tolerance": task.tolerance,
            "kernels": [kernel_json(task, kernels, i) for i in range(len(kernels))],
        }
        if report is not None:
            doc["check"] = check_json(task, kernels, report, state, safe)
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    elif report is None:
        show_kernels(task, kernels)
    else:
        show_check(task, kernels, report, state, safe, source)
    return EXIT_OK if report is None or report.satisfied else EXIT_NO


def _before(kernels: KernelSet, i: int) -> str | None:
    return kernels.plan[i].text() if i < len(kernels.plan) else None


def _comparison_json(task: Task, c: Comparison, values: tuple[float, ...] | None = None) -> dict[str, Any]:
    doc: dict[str, Any] = {"comparison": comparison(task, c), "origin": c.origin, "source": c.text}
    if values is not None:
        v = lhs_value(c, values)
        doc["value"] = v if math.isfinite(v) else None
    return doc


def kernel_json(task: Task, kernels: KernelSet, i: int) -> dict[str, Any]:
    kernel = kernels.kernels[i]
    return {
        "step": i,
        "before": _before(kernels, i),
        "impossible": kernel.impossible,
        "atoms": [task.atoms[a] for a in sorted(kernel.prop.pos)],
        "not_atoms": [task.atoms[a] for a in sorted(kernel.prop.neg)],
        "numeric": [_comparison_json(task, c) for c in kernel.num.comparisons],
        "defined": [task.fluents[f] for f in kernel.num.defined],
        "defined_expressions": [expression(task, e) for e in kernel.num.defined_exprs],
        "size": kernel.size(),
    }


def check_json(
    task: Task, kernels: KernelSet, report: KernelCheck, state: State, safe: tuple[GroundModality, ...]
) -> dict[str, Any]:
    step = report.step
    doc: dict[str, Any] = {
        "step": step,
        "before": _before(kernels, step),
        "satisfied": report.satisfied,
        "status": report.status.value,
        "impossible": report.impossible,
        "missing": [task.atoms[a] for a in report.missing],
        "unwanted": [task.atoms[a] for a in report.unwanted],
        "failing": [_comparison_json(task, c, state.values) for c in report.failing],
        "undefined": [task.fluents[f] for f in report.undefined],
        "undefined_expressions": [expression(task, e) for e in report.undefined_exprs],
    }
    if step < len(kernels.plan):
        current = kernels.plan[step]
        doc["modality"] = current.modality.name
        doc["modalities"] = [m.name for m in current.action.modalities]
        doc["safe_modalities"] = [m.name for m in safe]
    return doc


def _title(kernels: KernelSet, i: int) -> str:
    before = _before(kernels, i)
    where = f"before step {i} {before}" if before is not None else "the goal (empty suffix)"
    return f"[bold]K^{i}[/]  {escape(where)}"


def _lines(task: Task, kernel: Kernel) -> list[str]:
    lines = kernel_lines(task, kernel)
    if kernel.impossible is None and kernel.num.defined:
        lines.append("defined: " + ", ".join(task.fluents[f] for f in kernel.num.defined))
    return lines or ["(empty: every state)"]


def show_kernels(task: Task, kernels: KernelSet) -> None:
    console = Console(highlight=False, soft_wrap=True)
    console.print(f"{len(kernels)} kernels of a plan of {len(kernels.plan)} steps (thesis Ch. 8)")
    for i, kernel in enumerate(kernels.kernels):
        console.print(_title(kernels, i))
        for line in _lines(task, kernel):
            console.print(f"    {escape(line)}")


def show_check(
    task: Task,
    kernels: KernelSet,
    report: KernelCheck,
    state: State,
    safe: tuple[GroundModality, ...],
    source: str,
) -> None:
    console = Console(highlight=False, soft_wrap=True)
    step = report.step
    colour = {"valid": "green", "partially-valid": "yellow", "invalid": "red"}[report.status.value]
    verdict = "satisfies" if report.satisfied else "does not satisfy"
    console.print(
        f"{escape(source)} {verdict} K^{step}: the plan is [bold {colour}]{report.status.value}[/] at step {step}"
    )
    console.print(_title(kernels, step))
    for line in _lines(task, kernels.kernels[step]):
        console.print(f"    {escape(line)}")
    if report.impossible is not None:
        console.print(f"  no state satisfies K^{step}: {escape(report.impossible)}")
    for a in report.missing:
        console.print(f"  fails: {escape(task.atoms[a])} is false")
    for a in report.unwanted:
        console.print(f"  fails: {escape(task.atoms[a])} is true")
    for f in report.undefined:
        console.print(f"  fails: {escape(task.fluents[f])} is undefined")
    for e in report.undefined_exprs:
        console.print(f"  fails: {escape(expression(task, e))} is undefined (division by zero)")
    for c in report.failing:
        value = lhs_value(c, state.values)
        now = "undefined" if math.isnan(value) else number(value)
        origin = "the goal" if c.origin is None else f"step {c.origin}"
        console.print(f"  fails: {escape(comparison(task, c))}  (now {now}; from {origin}: {escape(c.text)})")
    if step < len(kernels.plan):
        current = kernels.plan[step]
        names = ", ".join(m.name for m in safe) if safe else "none"
        console.print(
            f"  safe modalities of step {step} {escape(current.action.name)}: {escape(names)} "
            f"(the plan uses {escape(current.modality.name)})"
        )
