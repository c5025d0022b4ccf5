"""``flexrr acts``: one mission on a terrain under ActS, narrated; and the ``--acts`` options of ``flexrr run``.

``flexrr acts DOMAIN PROBLEM PLAN --terrain DIR`` runs the plan under FLEX-RR
with every durative step (the drive) supervised by ActS on the terrain
simulator: the real map is the terrain's (D_init, or the fixed real map of a
shipped example) plus ``--noise-cm`` of correlated DEM error drawn from
``--seed``. It tells each chronicle recognised and each modality switch, and
ends with a summary: success, progress, share of the drive slowed, aborts.
Exit 0 when the mission succeeds, 1 when it fails, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rich.console import Console
from rich.table import Table

from flexrr.cli.acts_run import ActsNarrator, terrain_environment
from flexrr.cli.common import need_acts


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "acts",
        help="one mission on a terrain with its drives supervised by ActS (Ch. 9), narrated",
        description="Run PLAN under FLEX-RR with every durative step supervised by ActS on the terrain simulator "
        "(§9.6): chronicles recognised, modality switches, aborts, then a summary (success, progress, share "
        "slowed). Exit 0 success, 1 failure, 2 bad input.",
    )
    p.add_argument("domain", help="domain file or shipped domain name (rover-acts)")
    p.add_argument("problem", help="problem file (or shipped problem name)")
    p.add_argument("plan", help="plan file (or shipped plan name)")
    p.add_argument("--terrain", required=True, metavar="DIR", help="terrain folder, or a shipped one's name")
    p.add_argument(
        "--noise-cm", type=float, default=12.0, metavar="CM", help="DEM error per cell (default 12)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the DEM error and the sensors (default 0)")
    p.add_argument("--no-acts", action="store_true", help="ActS off: invariants abort, no modality change")
    p.add_argument(
        "--heuristic", choices=("thesis", "most-room", "closest"), default="thesis", help="tie-break (§9.4.2)"
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--log", metavar="FILE", help="write the event log (JSON lines) here")
    p.set_defaults(func=cmd_acts)


def mission_summary(summary: Any, records: list[dict[str, Any]]) -> dict[str, Any]:
    """Success, progress, share of the driven distance slowed, aborts, over the mission's durative steps."""
    driven = [r for r in records if r.get("event") == "acts"]
    total = sum(sum(r["driven_m"].values()) for r in driven)
    slow = sum(v for r in driven for k, v in r["driven_m"].items() if k == "safe")
    return {
        "outcome": summary.outcome,
        "reason": summary.reason,
        "drives": len(driven),
        "progress": sum(r["progress"] for r in driven) / len(driven) if driven else None,
        "slowed": slow / total if total > 0 else 0.0,
        "aborts": sum(r["outcome"] == "aborted" for r in driven),
        "switches": sum(len(r["switches"]) for r in driven),
        "reconfigurations": summary.reconfigurations,
        "replans": summary.replans,
        "final_state": summary.final_state,
    }


def cmd_acts(args: argparse.Namespace) -> int:
    need_acts()
    from flexrr.cli.common import load_plan, load_task
    from flexrr.cli.run_cmd import Narrator
    from flexrr.supervise.log import EventLog
    from flexrr.supervise.loop import Config, supervise

    task, _, _ = load_task(args.domain, args.problem)
    plan, _, _ = load_plan(task, args.domain, args.plan)
    from flexrr.supervise.environment import NO_NOISE

    env = terrain_environment(task, args.domain, args, NO_NOISE, ())
    config = Config(acts=True, acts_control=not args.no_acts, acts_heuristic=args.heuristic, reserve=0.0)
    console = Console(highlight=False, soft_wrap=True)
    narrate = ActsNarrator(console)
    steps = Narrator(console, task)

    def listen(event: dict[str, Any]) -> None:
        if event.get("event") == "acts":
            narrate(event)
        else:
            steps(event)

    log = EventLog(args.log, listener=None if args.json else listen)
    try:
        summary = supervise(task, plan, env, config, log)
    finally:
        log.close()
    doc = mission_summary(summary, log.events)
    if args.json:
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    else:
        table = Table(title="Mission summary", title_justify="left")
        table.add_column("")
        table.add_column("")
        progress = "–" if doc["progress"] is None else f"{100 * doc['progress']:.1f} %"
        for k, v in (
            ("success", "yes" if doc["outcome"] == "success" else f"no ({doc['reason']})"),
            ("progress of the drives", progress),
            ("distance at reduced speed", f"{100 * doc['slowed']:.1f} %"),
            ("aborts", str(doc["aborts"])),
            ("modality switches", str(doc["switches"])),
            ("reconfigurations / replans", f"{doc['reconfigurations']} / {doc['replans']}"),
        ):
            table.add_row(k, v)
        console.print(table)
    return 0 if summary.outcome == "success" else 1
