"""Terrains on disk: ``terrain.npz`` (the maps), ``missions.json`` (cell size, sites, missions), ``preview.png``.

A terrain folder holds the nominal map as the array ``nominal`` of
``terrain.npz`` (and, for a shipped example whose real terrain is fixed,
the array ``real`` of the same shape), and ``missions.json``::

    {"format": "flexrr-terrain", "version": 1, "cell_m": 1.0, "seed": 7,
     "sites": {"s0": [row, col], ...}, "missions": [{"name", "from", "to", "class", ...}]}

Everything read is checked: a missing file, an array of the wrong shape or
type, NaN heights, a site outside the map or a mission naming an unknown
site is a :class:`~flexrr.errors.UsageError` naming the file (exit 2 at
the command line). ``allow_pickle`` is off: nothing read is executed.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from flexrr.errors import UsageError
from flexrr.terrain.dem import Terrain, hillshade
from flexrr.terrain.missions import Mission

MAPS = "terrain.npz"
MISSIONS = "missions.json"
PREVIEW = "preview.png"
FORMAT = "flexrr-terrain"


def save(
    folder: str | Path, terrain: Terrain, missions: list[Mission], meta: dict[str, Any] | None = None
) -> None:
    """Write the maps and the missions of ``terrain`` into ``folder`` (created)."""
    out = Path(folder)
    try:
        out.mkdir(parents=True, exist_ok=True)
        arrays = {"nominal": terrain.nominal}
        if terrain.real is not None:
            arrays["real"] = terrain.real
        np.savez_compressed(out / MAPS, **arrays)  # type: ignore[arg-type]
        doc = {
            "format": FORMAT,
            "version": 1,
            **(meta or {}),
            "cell_m": terrain.cell_m,
            "sites": {k: list(v) for k, v in terrain.sites.items()},
            "missions": [m.as_json() for m in missions],
        }
        (out / MISSIONS).write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot write {exc.filename or out}: {exc.strerror}") from None


def _read_maps(path: Path) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any] | None]:
    try:
        with np.load(path, allow_pickle=False) as data:
            if "nominal" not in data.files:
                raise UsageError(f"{path}: no array 'nominal' (the nominal map)")
            nominal = np.asarray(data["nominal"])
            real = np.asarray(data["real"]) if "real" in data.files else None
    except FileNotFoundError:
        raise UsageError(f"{path}: no such file (a terrain folder holds {MAPS} and {MISSIONS})") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise UsageError(f"{path}: not a terrain map file ({exc})") from None
    return nominal, real


def _site(path: Path, name: str, value: Any) -> tuple[int, int]:
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, int) for v in value)):
        raise UsageError(f"{path}: site {name} must be [row, column] (two integers), not {value!r}")
    return int(value[0]), int(value[1])


def _mission(path: Path, doc: Any, sites: dict[str, tuple[int, int]]) -> Mission:
    try:
        start, end = str(doc["from"]), str(doc["to"])
        cells = tuple((int(r), int(c)) for r, c in doc.get("path", []))
        mission = Mission(
            str(doc["name"]),
            start,
            end,
            str(doc["class"]),
            float(doc["length_m"]),
            float(doc["hazard"]),
            cells,
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise UsageError(
            f"{path}: a mission must have name, from, to, class, length_m, hazard ({exc})"
        ) from None
    for site in (start, end):
        if site not in sites:
            raise UsageError(f"{path}: mission {mission.name} names the unknown site {site}")
    return mission


def load(folder: str | Path) -> tuple[Terrain, list[Mission], dict[str, Any]]:
    """The terrain, missions and metadata of a folder written by :func:`save` (or shipped)."""
    base = Path(folder)
    if not base.is_dir():
        raise UsageError(f"{folder}: not a terrain folder (make one with 'flexrr terrain generate')")
    nominal, real = _read_maps(base / MAPS)
    path = base / MISSIONS
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UsageError(f"{path}: no such file") from None
    except (OSError, ValueError) as exc:
        raise UsageError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise UsageError(f'{path}: not a flexrr terrain description (no "format": "{FORMAT}")')
    raw_sites = doc.get("sites", {})
    if not isinstance(raw_sites, dict):
        raise UsageError(f"{path}: 'sites' must map names to [row, column]")
    sites = {str(k): _site(path, str(k), v) for k, v in raw_sites.items()}
    cell = doc.get("cell_m", 1.0)
    if not isinstance(cell, (int, float)):
        raise UsageError(f"{path}: cell_m must be a number")
    if nominal.dtype.kind in "iu":
        nominal = nominal.astype(np.float64)
    terrain = Terrain(nominal, float(cell), sites, real)  # checks shapes, NaN, sites inside the map
    missions = [_mission(path, m, sites) for m in doc.get("missions", [])]
    meta = {k: v for k, v in doc.items() if k not in ("sites", "missions")}
    return terrain, missions, meta


def preview(path: str | Path, terrain: Terrain, missions: list[Mission]) -> Path:
    """A PNG hill-shade of the nominal map with the sites and the missions' paths (easy blue, difficult red)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
    rows, cols = terrain.shape
    extent = (0, cols * terrain.cell_m, rows * terrain.cell_m, 0)
    ax.imshow(hillshade(terrain.nominal, terrain.cell_m), cmap="gray", extent=extent)
    for m in missions:
        cells = np.asarray(m.cells, dtype=float) * terrain.cell_m
        if len(cells):
            ax.plot(
                cells[:, 1], cells[:, 0], color="tab:red" if m.kind == "difficult" else "tab:blue", lw=1.2
            )
    for name, (r, c) in terrain.sites.items():
        ax.plot(c * terrain.cell_m, r * terrain.cell_m, "o", color="gold", ms=4, mec="black")
        ax.annotate(
            name,
            (c * terrain.cell_m, r * terrain.cell_m),
            fontsize=7,
            xytext=(3, 3),
            textcoords="offset points",
        )
    ax.set_title("Nominal map D_init (hill-shade); paths: easy blue, difficult red")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    out = Path(path)
    try:
        fig.savefig(out, bbox_inches="tight")
    except OSError as exc:
        raise UsageError(f"cannot write {out}: {exc.strerror}") from None
    finally:
        plt.close(fig)
    return out
