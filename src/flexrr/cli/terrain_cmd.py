"""``flexrr terrain generate``: a synthetic terrain (§9.6) — maps, sites, easy and difficult missions, a preview.

Writes into DIR: ``terrain.npz`` (the nominal map D_init), ``missions.json``
(cell size, sites, the missions with their paths), ``preview.png`` (a
hill-shade with the paths), and for every mission a rover-acts problem and
plan (``MISSION.pddl``, ``MISSION.plan``) to run with
``flexrr acts rover-acts DIR/MISSION.pddl DIR/MISSION.plan --terrain DIR``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console

from flexrr.cli.common import need_acts
from flexrr.errors import UsageError


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "terrain",
        help="make a synthetic terrain with missions for ActS (§9.6)",
        description="Terrains for the ActS terrain simulator (§9.6).",
    )
    tsub = p.add_subparsers(dest="terrain_command", metavar="COMMAND")
    tsub.required = True
    g = tsub.add_parser(
        "generate",
        help="a nominal map, sites, easy and difficult missions, a PNG preview",
        description="Generate D_init from SEED (SIZE×SIZE cells of 1 m), pick sites, plan the drives between "
        "them on D_init, keep the easy and difficult ones (§9.6), and write them with a hill-shade preview. "
        "Exit 0, or 2 on bad usage.",
    )
    g.add_argument("--seed", type=int, default=0, help="seed of the map and the sites (default 0)")
    g.add_argument(
        "--size", type=int, default=256, metavar="N", help="cells per side, 1 m each (default 256)"
    )
    g.add_argument("--sites", type=int, default=20, metavar="K", help="sites to place (default 20)")
    g.add_argument("--missions", type=int, default=5, metavar="M", help="missions per class (default 5)")
    g.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write")
    g.add_argument("--json", action="store_true", help="print what was written as JSON")
    g.set_defaults(func=cmd_generate)


def mission_problem(name: str, start: str, end: str, length_m: float, speeds: dict[str, float]) -> str:
    """A rover-acts problem with the one drive of a mission (the distance is the planned path's length)."""
    speed = " ".join(f"(= ({m}_speed r1) {v:g})" for m, v in speeds.items())
    cons = {"safe": 2, "cruise": 3, "agile": 5}
    use = " ".join(f"(= ({m}_cons r1) {cons.get(m, 3)})" for m in speeds)
    return (
        f"; mission {name} of a generated terrain: drive from {start} to {end} ({length_m:.2f} m on D_init)\n"
        f"(define (problem {name})\n  (:domain planetary-rover-acts)\n  (:objects r1 - robot {start} {end} - site)\n"
        f"  (:init (in r1 {start}) (road {start} {end}) (= (distance {start} {end}) {length_m:.6g})\n"
        f"    (= (power r1) {10 * length_m + 100:.6g}) (= (memory r1) 8) (= (time) 0)\n"
        "    (= (memoryc r1) 0) (= (powerc r1) 0) (= (infoloss) 0) (= (comm_cost) 0)\n"
        f"    {speed}\n    {use}\n"
        "    (= (bandwidth-ch1 r1) 1) (= (ch1-cons r1) 6.5) (= (bandwidth-ch2 r1) 2) (= (ch2-cons r1) 7)\n"
        "    (= (lr-size r1) 1) (= (hr-size r1) 8)\n"
        "    (= (pitch r1) 0) (= (roll r1) 0) (= (pitch-derivative r1) 0) (= (roll-derivative r1) 0))\n"
        f"  (:goal (in r1 {end})))\n"
    )


def cmd_generate(args: argparse.Namespace) -> int:
    need_acts()
    from flexrr.acts.acts import speed_of
    from flexrr.acts.knowledge import load_knowledge
    from flexrr.terrain import store
    from flexrr.terrain.dem import Terrain, generate_nominal
    from flexrr.terrain.missions import CLASSES, find_missions, random_sites

    if not 16 <= args.size <= 2048:
        raise UsageError("--size must be between 16 and 2048 cells")
    if not 2 <= args.sites <= 200:
        raise UsageError("--sites must be between 2 and 200")
    if args.missions < 0:
        raise UsageError("--missions must not be negative")
    kb = load_knowledge("rover")
    speeds = {m.name: speed_of(kb, "drive", m.name) for m in kb.action("drive").modalities}
    nominal = generate_nominal(args.seed, args.size)
    terrain = Terrain(nominal, 1.0, random_sites(nominal.shape, args.sites, np.random.default_rng(args.seed)))
    missions = find_missions(terrain, speeds["cruise"], dict.fromkeys(CLASSES, args.missions))
    out = Path(args.output)
    store.save(out, terrain, missions, {"seed": args.seed, "size": args.size})
    files = [out / store.MAPS, out / store.MISSIONS, store.preview(out / store.PREVIEW, terrain, missions)]
    for m in missions:
        problem = out / f"{m.name}.pddl"
        plan = out / f"{m.name}.plan"
        try:
            problem.write_text(mission_problem(m.name, m.start, m.end, m.length_m, speeds), encoding="utf-8")
            plan.write_text(
                f"; {m.kind} mission, hazard {m.hazard:.2f}\n(drive r1 {m.start} {m.end}) @cruise\n"
            )
        except OSError as exc:
            raise UsageError(f"cannot write {exc.filename}: {exc.strerror}") from None
        files += [problem, plan]
    counts = {k: sum(m.kind == k for m in missions) for k in CLASSES}
    if args.json:
        doc = {"folder": str(out), "missions": counts, "files": [str(f) for f in files]}
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    else:
        console = Console(highlight=False)
        console.print(
            f"terrain {args.size}×{args.size} m (seed {args.seed}) in {out}: {len(terrain.sites)} sites, "
            f"{counts['easy']} easy and {counts['difficult']} difficult missions"
        )
        for m in missions:
            console.print(f"   {m.name:10} {m.kind:9} {m.length_m:6.1f} m  hazard {m.hazard:.2f}")
        console.print(f"preview: {out / store.PREVIEW}")
    return 0
