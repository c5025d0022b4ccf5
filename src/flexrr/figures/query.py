"""Reading a results database (the contract of ``flexrr.experiment.store``) into typed rows.

The database is opened read-only, so figures can be drawn while a campaign
is still writing to it. Each campaign is stored twice at most, as a full run
and as a ``--smoke`` run (``smoke`` is part of both tables' keys);
:func:`load` picks one per campaign: the full one when it has rows, unless
the caller asks for the smoke one.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from flexrr.errors import UsageError
from flexrr.experiment.row import RunRow
from flexrr.experiment.store import RUN_COLUMNS, CampaignInfo, decode_campaign, decode_row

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


#: One row of the ``runs`` table as a figure reads it: the campaigns' own row type.
Run = RunRow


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


def _run(path: str | Path, row: sqlite3.Row) -> Run:
    try:
        return decode_row({k: row[k] for k in row.keys()})  # noqa: SIM118 - sqlite3.Row is not a mapping
    except ValueError as exc:
        raise ResultsError(
            f"{path}: row {row['campaign']}/{row['case_id']}/{row['config']} is not a flexrr row ({exc})"
        ) from None


def _info(row: sqlite3.Row) -> CampaignInfo:
    return decode_campaign({k: row[k] for k in row.keys()})  # noqa: SIM118 - sqlite3.Row is not a mapping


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
                campaign, chosen, _info(info_row) if info_row else None, tuple(_run(path, r) for r in rows)
            )
        return out
    except sqlite3.DatabaseError as exc:
        raise ResultsError(f"{path}: cannot read the results database ({exc})") from None
    finally:
        conn.close()
