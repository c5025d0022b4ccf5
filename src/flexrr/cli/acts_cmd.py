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
import math
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from flexrr import domains
from flexrr.errors import UsageError
from flexrr.task.task import Task


def add_run_options(p: argparse.ArgumentParser) -> None:
    """The options of ``flexrr run`` that put the durative steps under ActS on a terrain."""
    p.add_argument(
        "--acts", action="store_true", help="supervise every durative step with ActS (Ch. 9) on --terrain"
    )
    p.add_argument(
        "--terrain", metavar="DIR", help="terrain folder (flexrr terrain generate), or a shipped one's name"
    )
    p.add_argument(
        "--noise-cm", type=float, default=None, metavar="CM", help="DEM error per cell, cm (default: none)"
    )
    p.add_argument(
        "--heuristic",
        choices=("thesis", "most-room", "closest"),
        default="thesis",
        help="ActS's tie-break among safe modalities (§9.4.2; default thesis)",
    )


def terrain_folder(domain_arg: str, terrain_arg: str | None) -> Path:
    """A terrain folder as given, or one shipped next to the domain (``situation-a``)."""
    if terrain_arg is None:
        raise UsageError("--acts needs --terrain DIR (make one with 'flexrr terrain generate')")
    given = Path(terrain_arg)
    if given.is_dir():
        return given
    shipped = Path(domains.resolve_domain(domain_arg)).parent / terrain_arg
    if shipped.is_dir():
        return shipped
    raise UsageError(f"{terrain_arg}: no such terrain folder")


def terrain_environment(
    task: Task, domain_arg: str, args: argparse.Namespace, noise: Any, events: Any
) -> Any:
    """The durative environment of ``flexrr run --acts`` / ``flexrr acts``."""
    from flexrr.acts.acts import speed_of
    from flexrr.acts.knowledge import knowledge_path, load_knowledge
    from flexrr.acts.supervision import TerrainEnvironment, TerrainSetup
    from flexrr.terrain import store
    from flexrr.terrain.dem import real_map

    terrain, _, _ = store.load(terrain_folder(domain_arg, args.terrain))
    cm = args.noise_cm
    if cm is not None and not (math.isfinite(cm) and 0 <= cm <= 100):
        raise UsageError("--noise-cm must be between 0 and 100")
    base = terrain.real if terrain.real is not None else terrain.nominal
    real = real_map(base, (cm or 0.0) / 100.0, args.seed)
    kb_path = knowledge_path(domains.resolve_domain(domain_arg))
    kb = load_knowledge(kb_path if kb_path.is_file() else "rover")
    speeds = {m.name: speed_of(kb, "drive", m.name) for m in kb.action("drive").modalities}
    setup = TerrainSetup(terrain, real, speeds, seed=args.seed, kb=kb)
    return TerrainEnvironment(task, setup, noise, events)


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


class ActsNarrator:
    """Tells what ActS did in each durative step, from its ``acts`` record."""

    def __init__(self, console: Console) -> None:
        self.console = console

    def __call__(self, event: dict[str, Any]) -> None:
        if event.get("event") != "acts":
            return
        c = self.console
        c.print(f"[bold]{event['action']}[/] under ActS{'' if event['acts'] else ' (off)'}:")
        happenings = [
            (x["t"], f"chronicle [cyan]{x['name']}[/] → {x['direction']}") for x in event["chronicles"]
        ]
        happenings += [(x["t"], f"modality [yellow]{x['from']} → {x['to']}[/]") for x in event["switches"]]
        for t, text in sorted(happenings, key=lambda h: h[0]):
            c.print(f"   t = {t:6.1f} s  {text}")
        if event["outcome"] == "aborted":
            c.print(
                f"   [red]aborted[/]: {event['violation']} violated, {100 * event['progress']:.1f} % of the way"
            )
        else:
            c.print(f"   [green]completed[/] in {event['duration']:.1f} s")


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
    from flexrr.cli.main import load_plan, load_task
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
