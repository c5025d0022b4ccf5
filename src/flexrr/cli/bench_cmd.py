"""``flexrr bench``: run the thesis' experiments (Ch. 7, §8.5) as resumable campaigns into SQLite.

``flexrr bench competence|scaling|optimise|kernel-replanning`` runs every
job of the campaign that has no row yet in ``--db`` (local worker processes,
or ``--dask ADDRESS``), shows a progress bar with ETA on stderr, and prints
a summary table (``--json``: a JSON document). ``flexrr bench status`` lists
what a database holds. Exit 0 when the campaign completed, whatever the
outcomes; 1 when jobs errored; 2 bad usage; 130 interrupted (finished rows
are kept, and the same command resumes).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import signal
import sys
import time
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from flexrr.errors import UsageError
from flexrr.experiment.campaign import CampaignResult, run_campaign, summarize
from flexrr.experiment.cases import CAMPAIGNS, SUITES, Job, Selection, jobs_for, stored_campaign
from flexrr.experiment.row import RowOutcome, RunRow
from flexrr.experiment.store import Store, check_database
from flexrr.experiment.tables import Summary

EXIT_OK, EXIT_ERRORS, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "bench",
        help="run the thesis' experiments (§7.2-7.4, §8.5) as resumable campaigns into SQLite",
        description="Run a campaign of the thesis' experiments: competence (§7.2: FLEX-RR, FLEX-R, FLEX-REPLAN "
        "on ZenoTravel, DriverLog, Rover), scaling (§7.3: ReCon from step 0, per backend), optimise (§7.4: the "
        "same minimising communication cost / fuel used), kernel-replanning (§8.5). Each (case, configuration) "
        "runs in a worker process under a hard time limit and becomes one row of the database; a campaign "
        "stopped at any moment resumes with the same command. 'flexrr bench status' lists a database.",
        epilog="Exit 0 when the campaign completed (whatever the outcomes), 1 when jobs errored, 2 bad usage, "
        "130 interrupted.",
    )
    p.add_argument("campaign", choices=[*CAMPAIGNS, "status"], help="the campaign to run, or status")
    p.add_argument("--smoke", action="store_true", help="a handful of cases per domain, budgets × 0.05")
    p.add_argument(
        "--workers", type=int, default=None, metavar="N", help="local worker processes (default: CPUs)"
    )
    p.add_argument("--dask", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:8786)")
    p.add_argument(
        "--db", default="results.sqlite", metavar="FILE", help="the database (default results.sqlite)"
    )
    p.add_argument(
        "--budget-scale",
        type=float,
        default=1.0,
        metavar="F",
        help="multiply the thesis' budgets (ReCon 30 s, Replan 170 s, …) by F (default 1)",
    )
    p.add_argument("--domains", nargs="+", metavar="DOMAIN", help="only these domains")
    p.add_argument("--limit", type=int, metavar="N", help="at most N cases per domain (and variant)")
    p.add_argument(
        "--suite",
        choices=SUITES,
        default="slack",
        help="competence: 'slack' (default: the §7.2 bounds re-drawn with room for the noise) or 'tight' (the "
        "generators' own bounds; stored as the campaign competence-tight in the same database)",
    )
    p.add_argument(
        "--benchmarks",
        metavar="DIR",
        help="a folder with zenotravel-numeric/p14..p20.pddl (kernel-replanning; default: the shipped IPC-2002 problems)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=cmd_bench)


def _selection(args: argparse.Namespace) -> Selection:
    if not (args.budget_scale > 0 and math.isfinite(args.budget_scale)):
        raise UsageError("--budget-scale must be a positive number")
    if args.limit is not None and args.limit < 1:
        raise UsageError("--limit must be at least 1")
    if args.workers is not None and args.workers < 1:
        raise UsageError("--workers must be at least 1")
    if args.dask and args.workers is not None:
        raise UsageError("--workers and --dask exclude each other (a Dask cluster has its own workers)")
    return Selection(
        smoke=args.smoke,
        domains=tuple(args.domains) if args.domains else None,
        limit=args.limit,
        budget_scale=args.budget_scale,
        suite=args.suite,
        benchmarks=os.path.abspath(args.benchmarks) if args.benchmarks else None,
    )


class Reporter:
    """Progress on stderr: a rich bar with ETA on a terminal, a line every 10 s otherwise, nothing with --quiet."""

    def __init__(self, campaign: str, total: int, skipped: int, quiet: bool) -> None:
        self.console = Console(stderr=True, highlight=False)
        self.quiet = quiet
        self.bar: Progress | None = None
        self.campaign = campaign
        self.total = total
        self.t0 = time.monotonic()
        self.last = 0.0
        self.skipped = skipped
        self.counts: dict[str, int] = {}
        if quiet:
            return
        if self.console.is_terminal:
            self.bar = Progress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[outcomes]}"),
                TimeElapsedColumn(),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                console=self.console,
                transient=False,
            )
            self.bar.start()
            self.task = self.bar.add_task(campaign, total=total, completed=skipped, outcomes="")
        else:
            self.console.print(f"{campaign}: {total} jobs, {skipped} already done")

    def __call__(self, row: RunRow, done: int, total: int) -> None:
        outcome = row.outcome.value
        self.counts[outcome] = self.counts.get(outcome, 0) + 1
        if self.quiet:
            return
        text = " ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))
        if self.bar is not None:
            self.bar.update(self.task, completed=done, outcomes=text)
            return
        now = time.monotonic()
        if now - self.last >= 10 or done == total:
            self.last = now
            ran = done - self.skipped
            elapsed = now - self.t0
            eta = elapsed / ran * (total - done) if ran else 0.0
            self.console.print(
                f"{self.campaign}: {done}/{total} ({text}), {elapsed:.0f} s elapsed, ETA {eta:.0f} s"
            )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _runner(args: argparse.Namespace) -> Any:
    if args.dask:
        from flexrr.experiment.dask_runner import DaskRunner

        return DaskRunner(args.dask)
    from flexrr.experiment.runner import LocalRunner

    return LocalRunner(args.workers or os.cpu_count() or 1)


def _fmt(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "NO"
    if isinstance(value, float):
        if 0 < abs(value) < 0.01:
            return f"{value:.2g}"
        return f"{value:.3f}"
    return str(value)


def print_summary(summary: Summary, console: Console) -> None:
    for table_doc in summary.tables:
        table = Table(title=table_doc.title, title_justify="left")
        for _, label in table_doc.columns:
            table.add_column(label)
        for row in table_doc.rows:
            table.add_row(*(_fmt(row.get(key)) for key, _ in table_doc.columns))
        console.print(table)


def cmd_bench(args: argparse.Namespace) -> int:
    check_database(Path(args.db))  # refuse a damaged or foreign --db before building anything
    if args.campaign == "status":
        return cmd_status(args)
    selection = _selection(args)
    if args.campaign == "kernel-replanning":
        _check_benchmarks(selection)
    if not args.quiet:
        Console(stderr=True, highlight=False).print(f"{args.campaign}: building the suite …")
    try:
        campaign = stored_campaign(args.campaign, selection.suite)
        jobs: list[Job] = jobs_for(args.campaign, selection)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    command = shlex.join(["flexrr", "bench", *sys.argv[2:]]) if _from_console() else _command(args)
    runner = _runner(args)
    signal.signal(signal.SIGTERM, _terminate)  # stop as cleanly on SIGTERM as on Ctrl-C
    try:
        with Store(args.db) as store:
            done = store.done(campaign, selection.smoke)
            skipped = sum(1 for j in jobs if j.key in done)
            reporter = Reporter(campaign, len(jobs), skipped, args.quiet)
            try:
                result = run_campaign(campaign, selection, store, runner, command, reporter, jobs)
            except KeyboardInterrupt:
                reporter.close()
                print(
                    f"flexrr: interrupted; finished rows are in {args.db}, the same command resumes",
                    file=sys.stderr,
                )
                return EXIT_INTERRUPTED
            reporter.close()
            keys = set(result.keys)
            rows = [r for r in store.runs(campaign, selection.smoke) if r.key in keys]
    finally:
        close = getattr(runner, "close", None)
        if close is not None:
            close()
    summary = summarize(campaign, rows, selection.scale)
    _report(result, summary, args)
    return EXIT_ERRORS if any(r.outcome is RowOutcome.ERROR for r in rows) else EXIT_OK


def _terminate(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _from_console() -> bool:
    return len(sys.argv) > 2 and sys.argv[1] == "bench"


def _command(args: argparse.Namespace) -> str:
    parts = ["flexrr", "bench", args.campaign]
    if args.smoke:
        parts.append("--smoke")
    for flag, value in (
        ("--workers", args.workers),
        ("--dask", args.dask),
        ("--db", args.db),
        ("--budget-scale", None if args.budget_scale == 1.0 else args.budget_scale),
        ("--limit", args.limit),
        ("--benchmarks", args.benchmarks),
    ):
        if value is not None:
            parts += [flag, str(value)]
    if args.domains:
        parts += ["--domains", *args.domains]
    if args.suite != "slack":
        parts += ["--suite", args.suite]
    return shlex.join(parts)


def _check_benchmarks(selection: Selection) -> None:
    from flexrr.experiment.kernel_cases import benchmarks_dir

    folder = benchmarks_dir(selection.benchmarks)
    if not (folder / "zenotravel-numeric" / "p14.pddl").is_file():
        raise UsageError(f"--benchmarks {folder}: no zenotravel-numeric/p14.pddl in it")


def _report(result: CampaignResult, summary: Summary, args: argparse.Namespace) -> None:
    doc = {
        "campaign": result.campaign,
        "smoke": result.smoke,
        "db": args.db,
        "jobs": result.total,
        "skipped": result.skipped,
        "ran": result.ran,
        "errors": result.errors,
        "complete": result.complete,
        "wall_s": result.wall_s,
        "summary": summary.as_json(),
    }
    if args.json:
        sys.stdout.write(json.dumps(doc, indent=2, default=str) + "\n")
        return
    console = Console(highlight=False, width=None if sys.stdout.isatty() else 200)
    print_summary(summary, console)
    console.print(
        f"{result.campaign}: {result.total} jobs, {result.skipped} already done, {result.ran} run now "
        f"({result.errors} errors) in {result.wall_s:.1f} s; database {args.db}"
    )


def cmd_status(args: argparse.Namespace) -> int:
    if not os.path.exists(args.db):
        raise UsageError(f"no database {args.db}")
    with Store(args.db) as store:
        statuses = store.status()
    if args.json:
        doc = [
            {
                "campaign": s.campaign,
                "smoke": s.smoke,
                "rows": s.rows,
                "outcomes": s.outcomes,
                "command": s.command,
                "started_at": s.started_at,
                "finished_at": s.finished_at,
                "wall_s": s.wall_s,
            }
            for s in statuses
        ]
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
        return EXIT_OK
    table = Table(title=f"Campaigns in {args.db}", title_justify="left")
    for column in ("campaign", "smoke", "rows", "outcomes", "finished", "wall s", "command"):
        table.add_column(column)
    for s in statuses:
        table.add_row(
            s.campaign,
            "yes" if s.smoke else "no",
            str(s.rows),
            " ".join(f"{k} {v}" for k, v in sorted(s.outcomes.items())),
            s.finished_at or ("running or stopped" if s.started_at else "–"),
            "–" if s.wall_s is None else f"{s.wall_s:.0f}",
            s.command or "",
        )
    Console(highlight=False, width=None if sys.stdout.isatty() else 200).print(table)
    return EXIT_OK
