"""The terrain of the §9.5.2 example: a straight 93 m corridor from A to B with a rough stretch D_init misses.

D_init is a gentle, even slope. The real terrain adds, over ``stretch_m``
metres from 30 m after A (with ramps of :data:`RAMP_M` at both ends), a
side-to-side corrugation of wavelength :data:`WAVELENGTH_M` that rolls the
rover by up to :data:`ROLL_DEG` degrees: at cruise (1 m/s) its roll changes
by more than the invariant's 5°/s, at safe speed (0.5 m/s) by about half.
D_init shows none of it (the path planner accepts the drive), which is the
§9.2 situation ActS is for. Situation A of §9.5.2 is a stretch of
:data:`SITUATION_A_M`, Situation B one of :data:`SITUATION_B_M`: the
slow-down ActS makes costs about 10 s and 20 s.
"""

from __future__ import annotations

import math

import numpy as np

from flexrr.terrain.dem import Terrain

ROWS, COLS = 48, 140
START, END = (24, 20), (24, 113)  # 93 m apart
RAMP_M = 8.0
WAVELENGTH_M = 8.0
ROLL_DEG = 9.0
SITUATION_A_M = 1.0
SITUATION_B_M = 10.5


def corridor(stretch_m: float) -> Terrain:
    """The corridor, its real map with a rough stretch of ``stretch_m`` metres (0: none)."""
    rows, cols = np.mgrid[0:ROWS, 0:COLS].astype(np.float64)
    nominal = 0.01 * cols + 0.005 * rows
    x0 = START[1] + 30.0
    x = cols - x0
    envelope = (
        np.clip(np.minimum(x, stretch_m + 2 * RAMP_M - x) / RAMP_M, 0.0, 1.0) if stretch_m > 0 else 0 * x
    )
    lateral = (rows - START[0]) * math.tan(math.radians(ROLL_DEG))
    real = nominal + envelope * lateral * np.sin(2 * math.pi * x / WAVELENGTH_M)
    return Terrain(nominal, 1.0, {"a": START, "b": END}, np.asarray(real))


SITUATIONS = {"situation-a": SITUATION_A_M, "situation-b": SITUATION_B_M}


def write_examples(folder: str) -> list[str]:
    """Write the terrain folders of Situations A and B into ``folder`` (how the shipped ones are made)."""
    from pathlib import Path

    from flexrr.terrain import store
    from flexrr.terrain.missions import Mission

    out = []
    for name, stretch in SITUATIONS.items():
        terrain = corridor(stretch)
        mission = Mission("a-b", "a", "b", "easy", 93.0, 0.0, ())
        meta = {"example": "thesis §9.5.2", "situation": name, "rough_stretch_m": stretch}
        target = Path(folder) / name
        store.save(target, terrain, [mission], meta)
        out.append(str(target))
    return out
