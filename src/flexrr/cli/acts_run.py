"""What ``flexrr run --terrain`` shares with ``flexrr acts``: the options, the environment, the narration.

Apart from :mod:`flexrr.cli.acts_cmd` so that ``run`` can use them and ``acts`` can use ``run``'s
narrator without an import cycle.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from rich.console import Console

from flexrr import domains
from flexrr.cli.common import need_acts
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
    need_acts()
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
