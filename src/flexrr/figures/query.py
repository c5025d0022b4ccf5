"""Reading a results database (the contract of ``flexrr.experiment.store``) into typed rows.

The database is opened read-only, so figures can be drawn while a campaign
is still writing to it. Each campaign is stored twice at most, as a full run
and as a ``--smoke`` run (``smoke`` is part of both tables' keys);
:func:`load` picks one per campaign: the full one when it has rows, unless
the caller asks for the smoke one.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from flexrr.errors import UsageError
from flexrr.experiment.store import RUN_COLUMNS

#: The campaigns of the thesis' experiments, in its order.
CAMPAIGNS: tuple[str, ...] = ("competence", "scaling", "optimise", "kernel-replanning")

#: The columns :mod:`flexrr.figures` reads; a database without them is not a flexrr results database.
REQUIRED_COLUMNS: Mapping[str, frozenset[str]] = {
    "campaigns": frozenset(
        {"campaign", "command", "smoke", "budget_scale", "versions", "started_at", "finished_at", "wall_s"}
    ),
    "runs": frozenset(RUN_COLUMNS),
}


class ResultsError(UsageError):
    """The database file is missing, unreadable, or not a flexrr results database."""


@dataclass(frozen=True, slots=True)
class CampaignInfo:
    """One row of the ``campaigns`` table: how the campaign was last run."""

    campaign: str
    smoke: bool
    command: str
    budget_scale: float
    versions: Mapping[str, Any]
    started_at: str
    finished_at: str | None
    wall_s: float | None

    @property
    def complete(self) -> bool:
        """True when the last run finished (``finished_at`` is set)."""
        return self.finished_at is not None


@dataclass(frozen=True, slots=True)
class Run:
    """One row of the ``runs`` table: one case under one configuration."""

    campaign: str
    smoke: bool
    case_id: str
    config: str
    domain: str
    variant: str
    size: int | None
    seed: int | None
    noise_seed: int | None
    noise_level: float | None
    plan_length: int | None
    outcome: str
    reason: str | None
    cpu_s: float | None
    wall_s: float | None
    repairs: int | None
    reconfigurations: int | None
    replans: int | None
    repair_cpu: tuple[float, ...] | None
    stability: float | None
    final_length: int | None
    optimal: bool | None
    objective: float | None
    variables: int | None
    constraints: int | None
    stats: Mapping[str, Any] = field(default_factory=dict)

    @property
    def seconds(self) -> float | None:
        """The CPU time of the job's solving part, or its wall time when no CPU time was recorded."""
        return self.cpu_s if self.cpu_s is not None else self.wall_s


@dataclass(frozen=True, slots=True)
class CampaignData:
    """The rows of one campaign as a figure sees them: the full or the smoke run, and how it was run."""

    campaign: str
    smoke: bool
    info: CampaignInfo | None
    runs: tuple[Run, ...]

    def configs(self) -> tuple[str, ...]:
        """The configurations that have rows, in the order they first appear."""
        return tuple(dict.fromkeys(r.config for r in self.runs))


def connect(path: str | Path) -> sqlite3.Connection:
    """Open ``path`` read-only and check that it is a flexrr results database.

    Raises :class:`ResultsError` (exit status 2 at the CLI) when the file
    does not exist, is not SQLite, or lacks the ``campaigns``/``runs``
    tables or their columns.
    """
    p = Path(path)
    if not p.is_file():
        raise ResultsError(f"{path}: no such results database")
    try:
        conn = sqlite3.connect(f"{p.resolve().as_uri()}?mode=ro", uri=True)
        conn.row_factory = sqlite3.Row
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    except sqlite3.DatabaseError as exc:
        raise ResultsError(f"{path}: not a flexrr results database ({exc})") from None
    for table, required in REQUIRED_COLUMNS.items():
        if table not in tables:
            conn.close()
            raise ResultsError(f"{path}: not a flexrr results database (no table '{table}')")
        columns = {r[1] for r in conn.execute(f"PRAGMA table_info({table})")}
        missing = sorted(required - columns)
        if missing:
            conn.close()
            raise ResultsError(
                f"{path}: not a flexrr results database (table '{table}' lacks {', '.join(missing)})"
            )
    return conn


def _json(text: str | None) -> Any:
    """A JSON column's value, or ``None`` when it is empty or not JSON (a figure never fails on one bad cell)."""
    if text is None or text == "":
        return None
    try:
        return json.loads(text)
    except (TypeError, ValueError):
        return None


def _floats(value: Any) -> tuple[float, ...] | None:
    if not isinstance(value, list):
        return None
    try:
        return tuple(float(x) for x in value)
    except (TypeError, ValueError):
        return None


#: The fields of :class:`Run` that :func:`_run` converts; every other one is its column as stored.
_CONVERTED = frozenset({"smoke", "variant", "repair_cpu", "optimal", "stats"})


def _run(row: sqlite3.Row) -> Run:
    stats = _json(row["stats"])
    optimal = row["optimal"]
    return Run(
        **{f.name: row[f.name] for f in fields(Run) if f.name not in _CONVERTED},
        smoke=bool(row["smoke"]),
        variant=row["variant"] or "",
        repair_cpu=_floats(_json(row["repair_cpu"])),
        optimal=None if optimal is None else bool(optimal),
        stats=stats if isinstance(stats, dict) else {},
    )


def _info(row: sqlite3.Row) -> CampaignInfo:
    versions = _json(row["versions"])
    return CampaignInfo(
        campaign=row["campaign"],
        smoke=bool(row["smoke"]),
        command=row["command"],
        budget_scale=float(row["budget_scale"]),
        versions=versions if isinstance(versions, dict) else {},
        started_at=row["started_at"],
        finished_at=row["finished_at"],
        wall_s=row["wall_s"],
    )


def _choose_smoke(conn: sqlite3.Connection, campaign: str, force_smoke: bool) -> bool | None:
    """Which run of ``campaign`` to show (True: the smoke run), or ``None`` when there is none to show.

    Forced: the smoke run, if it exists. Otherwise the full run when it has
    rows, else the smoke run when it has rows, else whichever is registered
    (a campaign that started and wrote nothing yet).
    """
    with_rows = {
        bool(r[0]) for r in conn.execute("SELECT DISTINCT smoke FROM runs WHERE campaign = ?", (campaign,))
    }
    registered = {
        bool(r[0]) for r in conn.execute("SELECT smoke FROM campaigns WHERE campaign = ?", (campaign,))
    }
    if force_smoke:
        return True if True in with_rows | registered else None
    for candidates in (with_rows, registered):
        if False in candidates:
            return False
        if True in candidates:
            return True
    return None


def load(path: str | Path, *, smoke: bool = False) -> dict[str, CampaignData]:
    """Every campaign that has rows or a ``campaigns`` entry in the database, keyed by campaign name.

    With ``smoke=True`` only the ``--smoke`` runs are read; otherwise a
    campaign's full run is preferred and its smoke run used when there is no
    full one. Campaigns absent from the database are absent from the result.
    """
    conn = connect(path)
    try:
        out: dict[str, CampaignData] = {}
        names = [
            r[0]
            for r in conn.execute("SELECT DISTINCT campaign FROM runs UNION SELECT campaign FROM campaigns")
        ]
        ordered = [c for c in CAMPAIGNS if c in names] + sorted(c for c in names if c not in CAMPAIGNS)
        for campaign in ordered:
            chosen = _choose_smoke(conn, campaign, smoke)
            if chosen is None:
                continue
            info_row = conn.execute(
                "SELECT * FROM campaigns WHERE campaign = ? AND smoke = ?", (campaign, int(chosen))
            ).fetchone()
            rows = conn.execute(
                "SELECT * FROM runs WHERE campaign = ? AND smoke = ? ORDER BY case_id, config",
                (campaign, int(chosen)),
            ).fetchall()
            out[campaign] = CampaignData(
                campaign, chosen, _info(info_row) if info_row else None, tuple(_run(r) for r in rows)
            )
        return out
    except sqlite3.DatabaseError as exc:
        raise ResultsError(f"{path}: cannot read the results database ({exc})") from None
    finally:
        conn.close()
