"""The rover on the terrain: its attitude along a path, and a drive sampled at 1 Hz (§9.6).

The rover is a rigid chassis on four wheels, ``wheelbase`` apart front to
back and ``track`` apart side to side (MER-sized defaults). On a height map
its pitch is the slope between the mean height under the front and the rear
wheels, its roll the slope between the left and the right wheels (heights
read by bilinear interpolation). :func:`attitude_profile` computes pitch
and roll at every ``ds`` metres of a path at once (numpy, no Python loop
over points), so a drive only has to look its position up once a second.

:class:`Drive` is the functional layer's view of one drive: it advances
along the path at the speed of the current modality (speed may change at
any tick), and reports pitch and roll with Gaussian sensor noise (an IMU's
:data:`SENSOR_NOISE_DEG`). Derivatives are the status estimator's business
(ActS), not the sensor's. Same seed, same samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from flexrr.terrain.dem import Grid

#: Standard deviation of the attitude sensor's noise (degrees).
SENSOR_NOISE_DEG = 0.05
#: Spacing (metres) of the precomputed attitude profile.
PROFILE_STEP_M = 0.05

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Rover:
    """The chassis: wheelbase and track (metres)."""

    wheelbase_m: float = 1.4
    track_m: float = 1.2

    def __post_init__(self) -> None:
        if not (self.wheelbase_m > 0 and self.track_m > 0):
            raise ValueError("wheelbase and track must be positive")


DEFAULT_ROVER = Rover()


@dataclass(frozen=True, slots=True)
class Profile:
    """Pitch and roll (degrees) at arc lengths ``s`` (metres, spaced by ``step``) along a path."""

    s: Array
    pitch: Array
    roll: Array
    step: float

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def at(self, s: Array | float) -> tuple[Array, Array]:
        """Pitch and roll at arc length(s) ``s`` (linear interpolation; clamped to the path)."""
        x = np.clip(np.asarray(s, dtype=np.float64) / self.step, 0.0, len(self.s) - 1.0)
        i = np.minimum(np.floor(x).astype(np.int64), len(self.s) - 2)
        f = x - i
        pitch = self.pitch[i] * (1 - f) + self.pitch[i + 1] * f
        roll = self.roll[i] * (1 - f) + self.roll[i + 1] * f
        return pitch, roll


def polyline(cells: Array, cell_m: float, smooth_cells: float = 2.0) -> Array:
    """A grid path (row, col per cell) as a smoothed polyline in metres (x = col, y = row)."""
    points = np.asarray(cells, dtype=np.float64)[:, ::-1] * cell_m
    if len(points) >= 5 and smooth_cells > 0:
        inner = ndimage.gaussian_filter1d(points, smooth_cells, axis=0, mode="nearest")
        inner[0], inner[-1] = points[0], points[-1]
        points = inner
    return points


def resample(points: Array, step: float) -> tuple[Array, Array]:
    """Points every ``step`` metres along a polyline, and their arc lengths."""
    seg = np.hypot(*np.diff(points, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(cum[-1])
    s = np.arange(0.0, total + 1e-9, step)
    if s[-1] < total - 1e-9:
        s = np.append(s, total)
    return np.stack([np.interp(s, cum, points[:, 0]), np.interp(s, cum, points[:, 1])], axis=1), s


def attitude_profile(
    grid: Grid, cell_m: float, points: Array, rover: Rover = DEFAULT_ROVER, step: float = PROFILE_STEP_M
) -> Profile:
    """Pitch and roll of ``rover`` every ``step`` metres along ``points`` (metres) on the height ``grid``."""
    xy, s = resample(points, step)
    tangent = np.gradient(xy, axis=0)
    norm = np.hypot(tangent[:, 0], tangent[:, 1])
    norm[norm == 0] = 1.0
    forward = tangent / norm[:, None]
    left = np.stack([-forward[:, 1], forward[:, 0]], axis=1)
    half_l, half_w = rover.wheelbase_m / 2, rover.track_m / 2
    wheels = [xy + a * half_l * forward + b * half_w * left for a in (1, -1) for b in (1, -1)]
    heights = [_height(grid, cell_m, w) for w in wheels]  # front-left, front-right, rear-left, rear-right
    front, rear = (heights[0] + heights[1]) / 2, (heights[2] + heights[3]) / 2
    lhs, rhs = (heights[0] + heights[2]) / 2, (heights[1] + heights[3]) / 2
    pitch = np.degrees(np.arctan((front - rear) / rover.wheelbase_m))
    roll = np.degrees(np.arctan((lhs - rhs) / rover.track_m))
    return Profile(s, np.asarray(pitch), np.asarray(roll), step)


def _height(grid: Grid, cell_m: float, xy: Array) -> Array:
    coords = np.stack([xy[:, 1] / cell_m, xy[:, 0] / cell_m])  # (row, col)
    return np.asarray(ndimage.map_coordinates(grid, coords, order=1, mode="nearest"), dtype=np.float64)


def nominal_samples(profile: Profile, speed: float, period_s: float = 1.0) -> tuple[Array, Array, Array]:
    """Times, pitch and roll sampled every ``period_s`` at constant ``speed`` (no sensor noise)."""
    n = max(1, math.ceil(profile.length / (speed * period_s)))
    t = np.arange(n + 1) * period_s
    pitch, roll = profile.at(np.minimum(t * speed, profile.length))
    return np.asarray(t, dtype=np.float64), pitch, roll


class Drive:
    """One drive along a profile: advance at the modality's speed, sample pitch and roll with sensor noise."""

    def __init__(self, profile: Profile, seed: int, sensor_noise_deg: float = SENSOR_NOISE_DEG) -> None:
        self.profile = profile
        self.rng = np.random.default_rng(seed)
        self.sensor_noise = sensor_noise_deg
        self.s = 0.0
        self.time = 0.0
        self.moving_s = 0.0
        #: metres driven in each modality
        self.driven: dict[str, float] = {}

    @property
    def done(self) -> bool:
        return self.s >= self.profile.length - 1e-9

    @property
    def progress(self) -> float:
        return min(1.0, self.s / self.profile.length) if self.profile.length > 0 else 1.0

    def advance(self, speed: float, modality: str, period_s: float) -> float:
        """Drive one period at ``speed`` (stopping at the end of the path); returns the seconds spent moving.

        The clock advances by a whole period even when the rover arrives
        within it, so samples stay one period apart (a derivative over a
        sliver of a second would be all sensor noise); :attr:`moving_s` is
        the exact time spent moving.
        """
        left = self.profile.length - self.s
        dt = min(period_s, left / speed) if speed > 0 else 0.0
        self.s = min(self.profile.length, self.s + speed * dt)
        self.driven[modality] = self.driven.get(modality, 0.0) + speed * dt
        self.time += period_s
        self.moving_s += dt
        return dt

    def attitude(self) -> tuple[float, float]:
        """Measured (pitch, roll) in degrees at the current position."""
        pitch, roll = self.profile.at(self.s)
        noise = self.rng.normal(0.0, self.sensor_noise, 2) if self.sensor_noise > 0 else (0.0, 0.0)
        return float(pitch) + float(noise[0]), float(roll) + float(noise[1])
