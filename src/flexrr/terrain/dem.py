"""Digital elevation models (§9.6): the nominal map D_init a mission is planned on, and the real map.

A :class:`Terrain` is a square grid of heights (metres, ``float64``) with a
cell size (metres) and named sites (grid cells). :func:`generate_nominal`
makes a synthetic D_init from a seed: broad hills plus a rolling relief
whose amplitude varies over the map (a *roughness* field), so that some
regions are gentle and others are near what the rover can take — the
terrain characteristics that separate the §9.6 easy and difficult missions.

:func:`real_map` is D_init plus the DEM's error: Gaussian noise with a
standard deviation of ``sigma_m`` in every cell (the thesis' six degrees are
10 to 15 cm). **The noise is spatially correlated**: white noise smoothed by
a Gaussian kernel of :data:`NOISE_CORRELATION_CELLS` cells and rescaled so
that each cell's standard deviation is still exactly ``sigma_m``. Why: a
DEM computed from stereo satellite images has errors that are correlated
over a few posts (its effective resolution is coarser than its posting),
and a rover does not feel independent 10-15 cm steps every metre — its
wheels span and ride over the terrain. Uncorrelated noise of 10-15 cm per
1 m cell would give roll changes of 5-8° between two samples at any speed,
so every drive would abort whatever ActS did.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from flexrr.errors import UsageError

#: Metres per grid cell (a HiRISE-like DTM posting).
CELL_M = 1.0
#: Standard deviation (cells) of the Gaussian kernel that correlates the DEM's error.
NOISE_CORRELATION_CELLS = 2.0
#: The six noise degrees of §9.6 (metres).
NOISE_DEGREES_M = (0.10, 0.11, 0.12, 0.13, 0.14, 0.15)

Grid = NDArray[np.float64]


@dataclass(frozen=True)
class Terrain:
    """A nominal DEM (D_init) with its cell size and sites; ``real`` is the real map when it is fixed.

    ``real`` is ``None`` for a map whose real terrain is drawn per run
    (:func:`real_map`); a shipped example may fix it (unmapped detail that
    is not noise).
    """

    nominal: Grid
    cell_m: float = CELL_M
    sites: dict[str, tuple[int, int]] = field(default_factory=dict)
    real: Grid | None = None

    def __post_init__(self) -> None:
        check_grid(self.nominal, "nominal map")
        if self.real is not None:
            check_grid(self.real, "real map")
            if self.real.shape != self.nominal.shape:
                raise UsageError(
                    f"real map has shape {self.real.shape}, the nominal map {self.nominal.shape}"
                )
        if not (math.isfinite(self.cell_m) and self.cell_m > 0):
            raise UsageError(f"cell size must be a positive number of metres, not {self.cell_m}")
        rows, cols = self.nominal.shape
        for name, (r, c) in self.sites.items():
            if not (0 <= r < rows and 0 <= c < cols):
                raise UsageError(f"site {name} at cell ({r}, {c}) is outside the {rows}×{cols} map")

    @property
    def shape(self) -> tuple[int, int]:
        rows, cols = self.nominal.shape
        return rows, cols


def check_grid(grid: object, what: str) -> None:
    """A height grid must be a finite 2-D float array of at least 8×8 cells."""
    if not isinstance(grid, np.ndarray) or grid.ndim != 2:
        shape = getattr(grid, "shape", None)
        raise UsageError(f"{what} must be a 2-D array of heights, not of shape {shape}")
    if min(grid.shape) < 8:
        raise UsageError(f"{what} is {grid.shape[0]}×{grid.shape[1]}: at least 8×8 cells are needed")
    if not np.issubdtype(grid.dtype, np.floating):
        raise UsageError(f"{what} must hold floating-point heights, not {grid.dtype}")
    if not np.all(np.isfinite(grid)):
        raise UsageError(f"{what} holds NaN or infinite heights")


def _smooth_noise(rng: np.random.Generator, shape: tuple[int, int], sigma_cells: float) -> Grid:
    """Unit-variance Gaussian noise correlated by a Gaussian kernel of ``sigma_cells`` (periodic edges)."""
    white = rng.standard_normal(shape)
    if sigma_cells <= 0:
        return white
    smooth = ndimage.gaussian_filter(white, sigma_cells, mode="wrap")
    return np.asarray(smooth / smooth.std(), dtype=np.float64)


def generate_nominal(seed: int, size: int, cell_m: float = CELL_M) -> Grid:
    """A synthetic D_init of ``size``×``size`` cells: hills, and a relief whose roughness varies by region.

    Heights in metres. The hills (correlation ~25 m, ±2 m) give slopes of a
    few degrees; the relief (correlation ~3 m) has an amplitude from 2 cm
    in the gentlest regions to 35 cm in the roughest, set by a smooth
    roughness field (correlation ~30 m).
    """
    if size < 16:
        raise UsageError(f"--size must be at least 16 cells, not {size}")
    rng = np.random.default_rng(seed)
    shape = (size, size)
    scale = 1.0 / cell_m
    hills = 2.0 * _smooth_noise(rng, shape, 25.0 * scale)
    roughness = ndimage.gaussian_filter(rng.standard_normal(shape), 30.0 * scale, mode="wrap")
    roughness = (roughness - roughness.min()) / max(float(np.ptp(roughness)), 1e-12)
    amplitude = 0.02 + 0.33 * roughness**1.5
    relief = amplitude * _smooth_noise(rng, shape, 3.0 * scale)
    return np.asarray(hills + relief, dtype=np.float64)


def real_map(nominal: Grid, sigma_m: float, seed: int) -> Grid:
    """D_init plus correlated Gaussian error of ``sigma_m`` metres per cell (see the module docstring)."""
    if not (math.isfinite(sigma_m) and sigma_m >= 0):
        raise UsageError(f"the noise must be a non-negative number of metres, not {sigma_m}")
    if sigma_m == 0:
        return nominal.copy()
    rng = np.random.default_rng(seed)
    noise = _smooth_noise(rng, nominal.shape, NOISE_CORRELATION_CELLS)
    return np.asarray(nominal + sigma_m * noise, dtype=np.float64)


def hillshade(grid: Grid, cell_m: float, azimuth_deg: float = 315.0, altitude_deg: float = 45.0) -> Grid:
    """The usual hill-shade of a DEM (0 dark … 1 lit), lit from ``azimuth_deg`` at ``altitude_deg``."""
    dy, dx = np.gradient(grid, cell_m)
    slope = np.arctan(np.hypot(dx, dy))
    aspect = np.arctan2(-dx, dy)
    az, alt = math.radians(azimuth_deg), math.radians(altitude_deg)
    shade = np.sin(alt) * np.cos(slope) + np.cos(alt) * np.sin(slope) * np.cos(az - aspect)
    return np.asarray(np.clip(shade, 0.0, 1.0), dtype=np.float64)
