"""The path planner over D_init (§9.6): reachability, distance, and the invariant along the path.

For each pair of sites the mission planner asks (i) whether B is reachable
from A, (ii) how far it is, (iii) whether the drive's invariant (Fig. 9.1)
holds along the path at the nominal speed. Grid shortest paths come from
scikit-image's :class:`skimage.graph.MCP_Geometric` (8-connected, diagonal
steps cost √2) over a cost per cell of ``1 + SLOPE_WEIGHT·tan²(slope)``,
which prefers flat ground without forbidding a short climb; cells steeper
than :data:`MAX_SLOPE_DEG` are impassable. The invariant is checked on the
rover's attitude along the smoothed path, sampled at 1 Hz at the nominal
speed on the nominal map: |pitch|, |roll| and the change per second of
each must stay within the limits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from skimage.graph import MCP_Geometric

from flexrr.terrain.dem import Grid
from flexrr.terrain.rover import (
    DEFAULT_ROVER,
    Array,
    Profile,
    Rover,
    attitude_profile,
    nominal_samples,
    polyline,
)

SLOPE_WEIGHT = 20.0
MAX_SLOPE_DEG = 25.0

#: Fig. 9.1's invariant: |pitch|, |roll| ≤ 30°, |d pitch|, |d roll| ≤ 5°/s.
DEFAULT_LIMITS: Mapping[str, float] = {
    "pitch": 30.0,
    "roll": 30.0,
    "pitch-derivative": 5.0,
    "roll-derivative": 5.0,
}


@dataclass(frozen=True, slots=True)
class PathCheck:
    """What the path planner says of one pair of sites: the path, its length, the nominal attitude peaks."""

    reachable: bool
    cells: Array  # (n, 2) row, col
    length_m: float
    peaks: dict[str, float]  # the largest |value| of each limited quantity along the path, nominal speed
    invariant_ok: bool

    @property
    def hazard(self) -> float:
        """The largest ratio of a derivative peak to its limit (0 … 1 when the invariant holds)."""
        return max(
            self.peaks.get("pitch-derivative", 0.0) / 5.0, self.peaks.get("roll-derivative", 0.0) / 5.0
        )


def cell_costs(nominal: Grid, cell_m: float) -> Grid:
    dy, dx = np.gradient(nominal, cell_m)
    tan2 = dx * dx + dy * dy
    costs: Grid = np.asarray(1.0 + SLOPE_WEIGHT * tan2, dtype=np.float64)
    costs[tan2 > math.tan(math.radians(MAX_SLOPE_DEG)) ** 2] = np.inf
    return np.asarray(costs, dtype=np.float64)


def peaks(profile: Profile, speed: float, period_s: float = 1.0) -> dict[str, float]:
    """Largest |pitch|, |roll| and |change per second| of each at ``speed``, sampled every ``period_s``."""
    _, pitch, roll = nominal_samples(profile, speed, period_s)
    out = {"pitch": float(np.max(np.abs(pitch))), "roll": float(np.max(np.abs(roll)))}
    out["pitch-derivative"] = float(np.max(np.abs(np.diff(pitch)))) / period_s if len(pitch) > 1 else 0.0
    out["roll-derivative"] = float(np.max(np.abs(np.diff(roll)))) / period_s if len(roll) > 1 else 0.0
    return out


class PathPlanner:
    """Shortest paths over one nominal map; one MCP run per start site serves every destination."""

    def __init__(self, nominal: Grid, cell_m: float, rover: Rover = DEFAULT_ROVER) -> None:
        self.nominal = nominal
        self.cell_m = cell_m
        self.rover = rover
        self.costs = cell_costs(nominal, cell_m)
        self._from: dict[tuple[int, int], MCP_Geometric] = {}

    def _mcp(self, start: tuple[int, int]) -> MCP_Geometric:
        found = self._from.get(start)
        if found is None:
            found = MCP_Geometric(self.costs, fully_connected=True)
            found.find_costs([start])
            self._from[start] = found
        return found

    def cells(self, start: tuple[int, int], end: tuple[int, int]) -> Array | None:
        """The cells of the cheapest path, or ``None`` when ``end`` cannot be reached."""
        if not (np.isfinite(self.costs[start]) and np.isfinite(self.costs[end])):
            return None
        mcp = self._mcp(start)
        try:
            path = mcp.traceback(end)
        except ValueError:
            return None
        if not path or tuple(path[0]) != tuple(start):
            return None
        return np.asarray(path, dtype=np.float64)

    def profile(self, cells: Array, grid: Grid | None = None) -> Profile:
        """The rover's attitude along the path on ``grid`` (default: the nominal map)."""
        points = polyline(cells, self.cell_m)
        return attitude_profile(self.nominal if grid is None else grid, self.cell_m, points, self.rover)

    def check(
        self,
        start: tuple[int, int],
        end: tuple[int, int],
        speed: float,
        limits: Mapping[str, float] = DEFAULT_LIMITS,
    ) -> PathCheck:
        """Reachability, distance and the invariant at ``speed`` for the drive ``start`` → ``end``."""
        cells = self.cells(start, end)
        if cells is None or len(cells) < 2:
            return PathCheck(False, np.zeros((0, 2)), math.inf, {}, False)
        profile = self.profile(cells)
        found = peaks(profile, speed)
        ok = all(found.get(name, 0.0) <= bound for name, bound in limits.items())
        return PathCheck(True, cells, profile.length, found, ok)
