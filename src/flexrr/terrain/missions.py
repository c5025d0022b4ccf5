"""Missions on a terrain (§9.6): sites, the drives between them, and their easy / difficult class.

A mission is one drive from a site A to a site B along the path the path
planner found on D_init. Only drives the planner accepts are missions: B
reachable, the path between :data:`MIN_LENGTH_M` and :data:`MAX_LENGTH_M`,
and the invariant of Fig. 9.1 holding on D_init at the nominal (cruise)
speed. The thesis classes its missions *by the terrain's characteristics*
and says no more; we class them by the **hazard** of the nominal path — its
largest change of pitch or roll per second at cruise speed, as a share of
the 5°/s limit: **easy** below :data:`EASY_BELOW`, **difficult** from
:data:`DIFFICULT_FROM` up to 1 (the invariant holds on the nominal map, but
with little room for what the map does not show). Drives in between are
not used, so that the classes differ clearly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexrr.terrain.dem import Terrain
from flexrr.terrain.paths import PathCheck, PathPlanner
from flexrr.terrain.rover import DEFAULT_ROVER, Rover

CLASSES = ("easy", "difficult")
EASY_BELOW = 0.45
DIFFICULT_FROM = 0.6
MIN_LENGTH_M = 40.0
MAX_LENGTH_M = 220.0
#: Sites are kept this many cells away from the map's edges.
MARGIN = 8


@dataclass(frozen=True, slots=True)
class Mission:
    """One drive of the campaign: its sites, class, path (cells) and the planner's nominal figures."""

    name: str
    start: str
    end: str
    kind: str  # "easy" | "difficult"
    length_m: float
    hazard: float
    cells: tuple[tuple[int, int], ...]

    def as_json(self) -> dict[str, object]:
        return {
            "name": self.name,
            "from": self.start,
            "to": self.end,
            "class": self.kind,
            "length_m": round(self.length_m, 3),
            "hazard": round(self.hazard, 4),
            "path": [list(c) for c in self.cells],
        }


def classify(check: PathCheck) -> str | None:
    """The class of a drive the planner checked, or ``None`` when it is not a mission."""
    if not (check.reachable and check.invariant_ok and MIN_LENGTH_M <= check.length_m <= MAX_LENGTH_M):
        return None
    if check.hazard < EASY_BELOW:
        return "easy"
    if check.hazard >= DIFFICULT_FROM:
        return "difficult"
    return None


def random_sites(shape: tuple[int, int], count: int, rng: np.random.Generator) -> dict[str, tuple[int, int]]:
    """``count`` sites ``s0``, ``s1``, … at random cells away from the edges."""
    rows, cols = shape
    return {
        f"s{k}": (int(rng.integers(MARGIN, rows - MARGIN)), int(rng.integers(MARGIN, cols - MARGIN)))
        for k in range(count)
    }


def find_missions(
    terrain: Terrain,
    speed: float,
    wanted: dict[str, int],
    rover: Rover = DEFAULT_ROVER,
    planner: PathPlanner | None = None,
) -> list[Mission]:
    """Up to ``wanted[class]`` missions of each class between the terrain's sites (in site order)."""
    planner = planner or PathPlanner(terrain.nominal, terrain.cell_m, rover)
    found: dict[str, list[Mission]] = {k: [] for k in wanted}
    names = list(terrain.sites)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            if all(len(found[k]) >= wanted[k] for k in wanted):
                break
            check = planner.check(terrain.sites[a], terrain.sites[b], speed)
            kind = classify(check)
            if kind is None or kind not in found or len(found[kind]) >= wanted[kind]:
                continue
            cells = tuple((int(r), int(c)) for r, c in check.cells)
            found[kind].append(Mission(f"{a}-{b}", a, b, kind, check.length_m, check.hazard, cells))
    return [m for k in wanted for m in found[k]]
