"""``flexrr run``, ``flexrr demo`` and ``flexrr stability``: supervise a plan, narrate it, compare plans."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from flexrr import domains
from flexrr.cli import acts_run
from flexrr.cli.args import number
from flexrr.cli.common import need_backend
from flexrr.deadline import budget, seconds
from flexrr.errors import UsageError
from flexrr.lang.planfile import read_plan_file
from flexrr.plan.planner import PlanStatus
from flexrr.plan.registry import PLANNER_NAMES, make_planner
from flexrr.recon.backends import BACKEND_NAMES, DEFAULT_BACKEND
from flexrr.report import write_report
from flexrr.supervise.environment import SimulatedEnvironment
from flexrr.supervise.events import read_events
from flexrr.supervise.ipc_log import IpcEventLog
from flexrr.supervise.log import EventLog
from flexrr.supervise.loop import MODES, RESERVE, Config, supervise
from flexrr.supervise.noise import check_noise, parse_noise
from flexrr.supervise.records import (
    Outcome,
    ReconDetails,
    Repair,
    RepairAnswer,
    RepairKind,
    ReplanDetails,
    ReserveDetails,
    RunSummary,
    StepRecord,
    StepStatus,
)
from flexrr.supervise.stability import Costs, distance, stability, trivial_cost
from flexrr.task.plan import Plan
from flexrr.task.task import Task


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--config", choices=MODES, default="flex-rr", help="FLEX-RR (default), FLEX-R or FLEX-REPLAN"
    )
    p.add_argument("--noise", help="noise on effects, e.g. 'power:gauss:0.15,time:uniform:0.1'")
    p.add_argument("--events", help="scripted exogenous events (JSON), or a shipped events name")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    p.add_argument(
        "--recon-budget", type=seconds, default=30.0, metavar="S", help="ReCon budget (default 30 s)"
    )
    p.add_argument(
        "--replan-budget",
        type=seconds,
        default=None,
        metavar="S",
        help="Replan budget (default 170 s, 200 s for flex-replan)",
    )
    p.add_argument(
        "--backend",
        choices=BACKEND_NAMES,
        default=DEFAULT_BACKEND,
        help=f"ReCon backend (default {DEFAULT_BACKEND})",
    )
    p.add_argument("--planner", choices=PLANNER_NAMES, default="builtin", help="replanner (default builtin)")
    p.add_argument("--planner-cmd", metavar="TEMPLATE", help="for --planner cmd")
    p.add_argument("--kernel-monitoring", action="store_true", help="monitor with numeric kernels (Def. 17)")
    p.add_argument(
        "--kernel-replanning", action="store_true", help="patch to the kernel before replanning (§8.4.3)"
    )
    p.add_argument(
        "--any", action="store_true", help="ReCon takes the first reconfiguration (thesis behaviour)"
    )
    p.add_argument(
        "--most-slack",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="of the fewest-change reconfigurations, take the one leaving the goals the most room (default: on; "
        "by the MILP of the [milp] extra, skipped without it)",
    )
    p.add_argument(
        "--reserve",
        type=float,
        default=RESERVE,
        metavar="K",
        help="keep K standard deviations of the model error observed so far in reserve on every numeric "
        "goal: ReCon tries for it first at an impasse, and restores it before a step when it is short "
        f"(default {RESERVE:g}; 0: the thesis' purely reactive FLEX-RR)",
    )
    p.add_argument("--log", metavar="FILE", help="write the event log (JSON lines) here")
    p.add_argument(
        "--ipc",
        action="store_true",
        help="in the event log, also give every plan in the IPC/VAL form (plan_ipc: flattened names, no @)",
    )
    acts_run.add_run_options(p)


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "run",
        help="execute a plan under supervision in the noisy simulator (FLEX-RR)",
        description="Supervise PLAN (or a plan found by the built-in planner) in the action simulator of §7.1: "
        "observe, predict, execute when valid, reconfigure when partially valid, replan when needed. "
        "Exit 0 success, 1 failure, 2 bad input.",
    )
    p.add_argument("domain", help="domain file or shipped domain name")
    p.add_argument("problem", help="problem file (or shipped problem name)")
    p.add_argument("plan", nargs="?", help="plan file (default: plan first with the built-in planner)")
    _common(p)
    p.add_argument(
        "--report", metavar="FILE.html", help="write the run's HTML report here (as 'flexrr report' does)"
    )
    p.add_argument("--json", action="store_true", help="print the final summary as one JSON object")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "demo",
        help="the Planetary Rover mission of §6.7.1, repaired by a reconfiguration and a replan",
        description="Run the shipped rover mission (Fig. 6.2) with a power anomaly after the first drive and "
        "a memory anomaly after the first picture, narrating what FLEX-RR does; ends with a summary table, the "
        "event log and an HTML report.",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    p.add_argument(
        "--noise", help="random noise on top of the two scripted anomalies, e.g. 'drive/power:uniform:0.01'"
    )
    p.add_argument("--out", default="flexrr-demo", metavar="DIR", help="where to write the log and report")
    p.add_argument("--config", choices=MODES, default="flex-rr", help="configuration (default flex-rr)")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser(
        "stability",
        help="distance and stability between two plans (§4.5.1)",
        description="D = cheapest transformation of PLAN_A into PLAN_B with insert/delete (alpha), modality "
        "change (gamma) and swap of neighbours (theta); stability = (trivial - D) / trivial.",
    )
    p.add_argument("plan_a")
    p.add_argument("plan_b")
    cost = number(low=0, high=1e12)  # a plan distance sums costs: keep the sums finite
    p.add_argument(
        "--alpha", type=cost, default=5.0, help="cost of an insertion or deletion (0 to 1e12, default 5)"
    )
    p.add_argument("--gamma", type=cost, default=1.0, help="cost of a modality change (0 to 1e12, default 1)")
    p.add_argument(
        "--theta", type=cost, default=6.0, help="cost of a swap of neighbours (0 to 1e12, default 6)"
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_stability)


class Narrator:
    """Tells a run in plain words as its events arrive."""

    def __init__(self, console: Console, task: Task) -> None:
        self.console = console
        self.task = task
        self.goal_fluents: list[str] = []

    def __call__(self, event: dict[str, Any]) -> None:
        c = self.console
        kind = event["event"]
        if kind == "start":
            c.print(
                f"[bold]Mission[/]: {len(event['plan'].splitlines())} steps, configuration "
                f"{event['config']['mode']}"
            )
            for line in event["plan"].splitlines():
                c.print(f"   {line}")
            return
        if kind == "summary":
            return
        if kind == "acts":  # a durative step under ActS (flexrr run --acts)
            acts_run.ActsNarrator(c)(event)
            return
        self.step(StepRecord.from_json(event))

    def step(self, event: StepRecord) -> None:
        c = self.console
        i, status = event.executed, event.status
        if status is StepStatus.GOAL:
            c.print(f"[green]✔ goal reached[/] after {i} step(s)")
            return
        if status is StepStatus.VALID:
            c.print(
                f"step {i}: plan [green]valid[/] from the observed state → execute {event.execute}"
                if event.execute is not None
                else f"step {i}: {event.error or ''}"
            )
            return
        failure = event.failure or {}
        where = "the goal" if failure.get("step") is None else f"step {failure.get('step')}"
        colour = "yellow" if status is StepStatus.PARTIALLY_VALID else "red"
        c.print(
            f"step {i}: plan [{colour}]{status.value}[/]: at {where}, {failure.get('condition', '')} would fail"
        )
        for repair in event.repairs or ():
            self.repair(repair, i)

    def repair(self, repair: Repair, i: int) -> None:
        c = self.console
        kind, answer = repair.kind, repair.answer
        timing = f"{repair.wall_s * 1000:.1f} ms"
        new_lines = [] if repair.plan is None else repair.plan.splitlines()[i:]
        if kind is RepairKind.RECONFIGURE:
            details = repair.details
            if answer is RepairAnswer.RECONFIGURED:
                changed = details.changed if isinstance(details, ReconDetails | ReserveDetails) else None
                c.print(
                    f"   ReCon reconfigures {changed} modality(ies) in {timing} "
                    f"(stability {repair.stability_previous:.3f}):"
                )
                for line in new_lines:
                    c.print(f"      {line}")
            else:
                conflict = details.conflict if isinstance(details, ReconDetails) else ()
                c.print(
                    f"   ReCon: {answer.value} ({timing})"
                    + (f"; conflict: {', '.join(conflict)}" if conflict else "")
                )
        elif repair.plan is not None:
            length = repair.details.length if isinstance(repair.details, ReplanDetails) else "?"
            c.print(
                f"   Replan ({kind.value}) finds {length} new step(s) in {timing} "
                f"(stability {repair.stability_previous:.3f}):"
            )
            for line in new_lines:
                c.print(f"      {line}")
        else:
            c.print(f"   Replan: {answer.value} ({timing})")


def summary_table(summary: RunSummary, title: str = "Run summary") -> Table:
    table = Table(title=title, title_justify="left")
    table.add_column("")
    table.add_column("")
    rows = [
        ("outcome", summary.outcome.value),
        ("reason", summary.reason),
        ("steps executed", str(summary.steps)),
        ("reconfigurations", str(summary.reconfigurations)),
        ("replans", str(summary.replans)),
        ("kernel replans", str(summary.kernel_replans)),
        ("repair CPU", f"{summary.repair_cpu_s:.3f} s"),
        ("stability vs original", f"{summary.stability:.3f}"),
    ]
    for k, v in rows:
        table.add_row(k, v)
    return table


def _setup(args: argparse.Namespace) -> tuple[Task, Plan, Config, Any]:
    from flexrr.cli.common import load_plan, load_task

    task, _, _ = load_task(args.domain, args.problem)
    if args.plan is not None:
        plan, _, _ = load_plan(task, args.domain, args.plan)
    else:
        result = make_planner("builtin").solve(task, task.init, task.goal, args.replan_budget or 170.0)
        if result.status is not PlanStatus.SOLVED:
            raise UsageError(f"no PLAN given and the built-in planner found none ({result.status.value})")
        plan = result.plan
    events: tuple[Any, ...] = ()
    if args.events:
        path = domains.resolve_in(domains.resolve_domain(args.domain), args.events, "events")
        events = read_events(path, task.domain, task.problem)
    config = Config(
        mode=args.config,
        recon_budget_s=args.recon_budget,
        replan_budget_s=args.replan_budget,
        backend=args.backend,
        planner=args.planner,
        planner_cmd=args.planner_cmd,
        minimal_change=not args.any,
        most_slack=args.most_slack,
        reserve=args.reserve,
        kernel_monitoring=args.kernel_monitoring,
        kernel_replanning=args.kernel_replanning,
        acts=getattr(args, "acts", False),
        acts_heuristic=getattr(args, "heuristic", "thesis"),
    )
    noise = parse_noise(args.noise)
    check_noise(noise, task)
    if config.acts:  # durative steps under ActS on a terrain (Ch. 9)
        env: Any = acts_run.terrain_environment(task, args.domain, args, noise, events)
        return task, plan, config, env
    env = SimulatedEnvironment(task, noise, events, seed=args.seed)
    return task, plan, config, env


def cmd_run(args: argparse.Namespace) -> int:
    need_backend(args.backend)
    for name in ("recon_budget", "replan_budget"):  # argparse checks them too; the demo builds its own args
        value = getattr(args, name)
        if value is not None:
            budget(value, f"--{name.replace('_', '-')}")
    if not 0 <= args.reserve <= 10:
        raise UsageError("--reserve must be between 0 and 10")
    task, plan, config, env = _setup(args)
    console = Console(highlight=False, soft_wrap=True)
    listener = None if args.json else Narrator(console, task)
    log = (
        IpcEventLog(task, args.log, listener=listener) if args.ipc else EventLog(args.log, listener=listener)
    )
    try:
        summary = supervise(task, plan, env, config, log)
    finally:
        log.close()
    if args.json:
        sys.stdout.write(json.dumps(summary.as_json(), indent=2) + "\n")
    else:
        console.print(summary_table(summary))
        if args.log:
            console.print(f"event log: {args.log}")
    if args.report:
        path = write_report(log.events, args.report)
        if not args.json:
            console.print(f"report: {path}")
    return 0 if summary.outcome is Outcome.SUCCESS else 1


def cmd_demo(args: argparse.Namespace) -> int:
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create {out}: {exc.strerror}") from None
    log_path = out / "run.jsonl"
    demo = argparse.Namespace(
        domain="rover",
        problem="fig6-2",
        plan="fig6-2",
        config=args.config,
        noise=args.noise,
        events="demo",
        seed=args.seed,
        recon_budget=30.0,
        replan_budget=None,
        backend=DEFAULT_BACKEND,
        planner="builtin",
        planner_cmd=None,
        kernel_monitoring=False,
        kernel_replanning=False,
        any=False,
        most_slack=True,
        reserve=RESERVE,
    )
    task, plan, config, env = _setup(demo)
    console = Console(highlight=False, soft_wrap=True)
    console.print(
        "[bold]flexrr demo[/]: the Planetary Rover of §6.7.1 must take pictures at B and C and send "
        "them home with power > 300, time < 50 and its memory restored. Two things go wrong: the "
        "first drive uses 40 more power than modelled, and after the first picture the memory turns "
        "out to be full." + (f" Noise: {args.noise}, seed {args.seed}." if args.noise else "") + "\n"
    )
    log = EventLog(log_path, listener=Narrator(console, task))
    try:
        summary = supervise(task, plan, env, config, log)
    finally:
        log.close()
    console.print()
    console.print(summary_table(summary, "Demo summary"))
    report = write_report(log.events, out / "report.html")
    console.print(f"event log: {log_path}\nreport:    {report}")
    return 0 if summary.outcome is Outcome.SUCCESS else 1


def _plan_items(path: str) -> list[tuple[str, str]]:
    return [(f"({' '.join((ln.name, *ln.args))})", ln.modality or "default") for ln in read_plan_file(path)]


def cmd_stability(args: argparse.Namespace) -> int:
    costs = Costs(args.alpha, args.gamma, args.theta)
    a, b = _plan_items(args.plan_a), _plan_items(args.plan_b)
    d = distance(a, b, costs)
    doc = {"distance": d, "trivial": trivial_cost(a, b, costs), "stability": stability(a, b, costs)}
    if args.json:
        sys.stdout.write(json.dumps(doc) + "\n")
    else:
        Console(highlight=False).print(
            f"distance {d:g}, trivial {doc['trivial']:g}, stability {doc['stability']:.4f}"
        )
    return 0
