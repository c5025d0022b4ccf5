"""The results database (SQLite, one file): the ``campaigns`` and ``runs`` tables and how rows get in.

The schema is the contract between the campaign engine and ``flexrr
figures``: one ``runs`` row per (campaign, smoke, case, configuration),
written once, when its job ends, in its own transaction. The database is in
WAL mode, so a campaign killed at any moment — even by SIGKILL of the main
process — leaves every committed row intact, and a restart with the same
command skips the jobs whose row exists (:meth:`Store.done`).

Only the process that runs the campaign writes; workers return their rows to
it (SQLite is not a database to write from many machines at once). Two
campaign processes on one file share the work: each *claims* the jobs it will
run in the ``claims`` table, in one ``BEGIN IMMEDIATE`` transaction, and skips
those another live process holds (:meth:`Store.claim`).

A file that is not a flexrr results database — garbage, text, a truncated or
a foreign SQLite file, a folder — is refused (:class:`DatabaseRefused`)
before anything is written to it.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from flexrr.errors import UsageError
from flexrr.experiment.row import RunRow

SCHEMA = """
CREATE TABLE IF NOT EXISTS campaigns (
  campaign TEXT NOT NULL,
  command TEXT NOT NULL,
  smoke INTEGER NOT NULL,
  budget_scale REAL NOT NULL,
  versions TEXT NOT NULL,
  started_at TEXT NOT NULL, finished_at TEXT,
  wall_s REAL,
  PRIMARY KEY (campaign, smoke)
);
CREATE TABLE IF NOT EXISTS runs (
  campaign TEXT NOT NULL,
  smoke INTEGER NOT NULL,
  case_id TEXT NOT NULL,
  config TEXT NOT NULL,
  domain TEXT NOT NULL,
  variant TEXT NOT NULL,
  size INTEGER, seed INTEGER, noise_seed INTEGER, noise_level REAL,
  plan_length INTEGER,
  outcome TEXT NOT NULL,
  reason TEXT,
  cpu_s REAL,
  wall_s REAL,
  repairs INTEGER, reconfigurations INTEGER, replans INTEGER,
  repair_cpu TEXT,
  stability REAL,
  final_length INTEGER,
  optimal INTEGER,
  objective REAL,
  variables INTEGER, constraints INTEGER,
  stats TEXT,
  seed_info TEXT,
  finished_at TEXT NOT NULL,
  PRIMARY KEY (campaign, smoke, case_id, config)
);
CREATE TABLE IF NOT EXISTS claims (
  campaign TEXT NOT NULL,
  smoke INTEGER NOT NULL,
  case_id TEXT NOT NULL,
  config TEXT NOT NULL,
  claimed_by TEXT NOT NULL,
  claimed_at TEXT NOT NULL,
  PRIMARY KEY (campaign, smoke, case_id, config)
);
"""
#: The columns of ``campaigns``, in table order.
CAMPAIGN_COLUMNS = (
    "campaign",
    "command",
    "smoke",
    "budget_scale",
    "versions",
    "started_at",
    "finished_at",
    "wall_s",
)

#: The tables of a results database and the columns each must have (``claims`` is added when missing).
TABLES = {
    "campaigns": set(CAMPAIGN_COLUMNS),
    "runs": {"campaign", "smoke", "case_id", "config", "outcome", "finished_at"},
}
SQLITE_HEADER = b"SQLite format 3\x00"


class DatabaseRefused(UsageError):
    """A ``--db`` that is not a flexrr results database (or not a new file): nothing was written to it."""


def check_database(path: Path) -> None:
    """Refuse ``path`` unless it is absent, empty, an empty SQLite database, or a sound results database.

    The file is only read (SQLite opened read-only), so a refused file is left byte for byte as it was.
    """
    if path.is_dir():
        raise DatabaseRefused(f"{path} is a directory, not a results database")
    if not path.exists():
        if not path.parent.is_dir():
            raise DatabaseRefused(f"{path}: no folder {path.parent} to create the database in")
        return
    try:
        with path.open("rb") as f:
            header = f.read(len(SQLITE_HEADER))
    except OSError as exc:
        raise DatabaseRefused(f"{path}: cannot read it ({exc.strerror})") from None
    if not header:
        return  # an empty file is an empty SQLite database (SQLite itself takes it so)
    if header != SQLITE_HEADER:
        raise DatabaseRefused(
            f"{path} is not an SQLite file, not a flexrr results database (give another --db)"
        )
    try:
        # immutable: no lock, no -wal or -shm file made beside it; the file is only read
        conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro&immutable=1", uri=True)
        try:
            verdict = conn.execute("PRAGMA quick_check").fetchone()
            tables = {
                str(name): {str(c[1]) for c in conn.execute(f"PRAGMA table_info('{name}')")}
                for (name,) in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'").fetchall()
            }
        finally:
            conn.close()
    except sqlite3.DatabaseError as exc:
        raise DatabaseRefused(f"{path} is a damaged SQLite file ({exc}), not a results database") from None
    if verdict is None or verdict[0] != "ok":
        raise DatabaseRefused(f"{path} is a damaged SQLite file ({verdict[0] if verdict else 'no answer'})")
    if not tables:
        return  # an empty SQLite database: ours to fill
    for table, columns in TABLES.items():
        missing = sorted(columns - tables.get(table, set()))
        if missing:
            why = f"no table '{table}'" if table not in tables else f"'{table}' lacks {', '.join(missing)}"
            raise DatabaseRefused(
                f"{path} is an SQLite file of something else, not a flexrr results database ({why})"
            )


def owner_id() -> str:
    """Who claims jobs: ``host:pid``."""
    return f"{socket.gethostname()}:{os.getpid()}"


def _alive(owner: str) -> bool:
    """Whether the process that made a claim may still be running (another host: assume so)."""
    host, _, pid = owner.rpartition(":")
    if host != socket.gethostname() or not pid.isdigit():
        return True
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


#: The columns of ``runs``, in table order.
RUN_COLUMNS = (
    "campaign",
    "smoke",
    "case_id",
    "config",
    "domain",
    "variant",
    "size",
    "seed",
    "noise_seed",
    "noise_level",
    "plan_length",
    "outcome",
    "reason",
    "cpu_s",
    "wall_s",
    "repairs",
    "reconfigurations",
    "replans",
    "repair_cpu",
    "stability",
    "final_length",
    "optimal",
    "objective",
    "variables",
    "constraints",
    "stats",
    "seed_info",
    "finished_at",
)
#: Columns stored as JSON text; :func:`encode_row` serialises them.
JSON_COLUMNS = ("repair_cpu", "stats", "seed_info")

Key = tuple[str, str]  # (case_id, config)


def now() -> str:
    """The current UTC time in ISO 8601 (seconds)."""
    return datetime.now(UTC).replace(microsecond=0).isoformat()


def encode_row(row: RunRow) -> dict[str, object]:
    """A row ready for ``INSERT`` (a JSON edge): JSON columns as text, booleans as 0/1, ``finished_at`` set."""
    out = row.as_json()
    for column in JSON_COLUMNS:
        value = out[column]
        if value is not None:
            out[column] = json.dumps(value, sort_keys=True)
    for column, value in out.items():
        if isinstance(value, bool):
            out[column] = int(value)
    if out["finished_at"] is None:
        out["finished_at"] = now()
    return out


def decode_row(cells: Mapping[str, object]) -> RunRow:
    """The :class:`RunRow` of a ``runs`` row read from SQLite (a JSON edge: its JSON columns are text).

    A JSON cell that is not JSON, or stats of another shape than the campaign's, do not fail: the cell reads
    as ``None``, the stats as :class:`~flexrr.experiment.row.OtherStats`. ``ValueError`` when the outcome is
    not one of :class:`~flexrr.experiment.row.RowOutcome`.
    """
    return RunRow.from_json(cells)


@dataclass(frozen=True, slots=True)
class CampaignInfo:
    """One row of the ``campaigns`` table: how the campaign was last run."""

    campaign: str
    smoke: bool
    command: str
    budget_scale: float
    versions: Mapping[str, str]
    started_at: str
    finished_at: str | None
    wall_s: float | None

    @property
    def complete(self) -> bool:
        """True when the last run finished (``finished_at`` is set)."""
        return self.finished_at is not None


def decode_campaign(cells: Mapping[str, object]) -> CampaignInfo:
    """The :class:`CampaignInfo` of a ``campaigns`` row read from SQLite (``versions`` is JSON text)."""
    try:
        versions = json.loads(str(cells["versions"]))
    except (TypeError, ValueError):
        versions = None
    wall = cells["wall_s"]
    budget_scale = cells["budget_scale"]
    return CampaignInfo(
        campaign=str(cells["campaign"]),
        smoke=bool(cells["smoke"]),
        command=str(cells["command"]),
        budget_scale=float(budget_scale) if isinstance(budget_scale, int | float) else 1.0,
        versions={str(k): str(v) for k, v in versions.items()} if isinstance(versions, dict) else {},
        started_at=str(cells["started_at"]),
        finished_at=None if cells["finished_at"] is None else str(cells["finished_at"]),
        wall_s=float(wall) if isinstance(wall, int | float) else None,
    )


@dataclass(frozen=True, slots=True)
class CampaignStatus:
    """What ``flexrr bench status`` shows for one campaign: rows done, outcomes, last run."""

    campaign: str
    smoke: bool
    rows: int
    outcomes: dict[str, int]
    command: str | None
    started_at: str | None
    finished_at: str | None
    wall_s: float | None


class Store:
    """A results database; every write is its own committed transaction."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        check_database(self.path)
        try:
            # autocommit mode (isolation_level=None): each statement, or explicit BEGIN..COMMIT, is a transaction
            self.db = sqlite3.connect(str(self.path), timeout=60.0, isolation_level=None)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            self.db.executescript(SCHEMA)
        except sqlite3.Error as exc:
            raise DatabaseRefused(f"{self.path}: cannot open it as a results database ({exc})") from None

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- campaigns
    def start_campaign(
        self, campaign: str, smoke: bool, command: str, budget_scale: float, versions: Mapping[str, str]
    ) -> None:
        """Record that a run of ``campaign`` starts (its ``finished_at`` is NULL until :meth:`finish_campaign`).

        A recorded ``wall_s`` is kept: it is the time of the run that finished
        the campaign, and a re-run with nothing to do must not replace it.
        """
        self.db.execute(
            "INSERT INTO campaigns (campaign, command, smoke, budget_scale, versions, started_at, finished_at,"
            " wall_s) VALUES (?, ?, ?, ?, ?, ?, NULL, NULL) ON CONFLICT (campaign, smoke) DO UPDATE SET"
            " command = excluded.command, budget_scale = excluded.budget_scale, versions = excluded.versions,"
            " started_at = excluded.started_at, finished_at = NULL",
            (campaign, command, int(smoke), budget_scale, json.dumps(dict(versions), sort_keys=True), now()),
        )

    def finish_campaign(self, campaign: str, smoke: bool, wall_s: float, ran: int = 1) -> None:
        """Record the end of a complete campaign; with ``ran == 0`` the recorded wall time stays."""
        self.db.execute(
            "UPDATE campaigns SET finished_at = ?, wall_s = CASE WHEN ? = 0 AND wall_s > 0 THEN wall_s"
            " ELSE ? END WHERE campaign = ? AND smoke = ?",
            (now(), ran, wall_s, campaign, int(smoke)),
        )

    # ---------------------------------------------------------------- claims
    def claim(self, campaign: str, smoke: bool, keys: Iterable[Key], limit: int, owner: str) -> list[Key]:
        """Claim up to ``limit`` of ``keys`` that have no row and no live claimant, in one transaction.

        ``BEGIN IMMEDIATE`` takes the write lock before reading, so two
        processes never claim the same job. A claim of a process that has
        died (same host, pid gone) or of ``owner`` itself is taken over.
        """
        self.db.execute("BEGIN IMMEDIATE")
        try:
            done = self.done(campaign, smoke)
            held = {
                (str(c), str(k)): str(by)
                for c, k, by in self.db.execute(
                    "SELECT case_id, config, claimed_by FROM claims WHERE campaign = ? AND smoke = ?",
                    (campaign, int(smoke)),
                )
            }
            live: dict[str, bool] = {}
            mine: list[Key] = []
            for key in keys:
                if len(mine) >= limit:
                    break
                if key in done:
                    continue
                by = held.get(key)
                if by is not None and by != owner and live.setdefault(by, _alive(by)):
                    continue
                mine.append(key)
            self.db.executemany(
                "INSERT INTO claims (campaign, smoke, case_id, config, claimed_by, claimed_at)"
                " VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (campaign, smoke, case_id, config) DO UPDATE SET"
                " claimed_by = excluded.claimed_by, claimed_at = excluded.claimed_at",
                [(campaign, int(smoke), c, k, owner, now()) for c, k in mine],
            )
            self.db.execute("COMMIT")
        except BaseException:
            self.db.execute("ROLLBACK")
            raise
        return mine

    def release(self, owner: str) -> None:
        """Drop every claim of ``owner`` (the jobs it ran have rows; the others are free again)."""
        self.db.execute("DELETE FROM claims WHERE claimed_by = ?", (owner,))

    def campaign_row(self, campaign: str, smoke: bool) -> CampaignInfo | None:
        """How ``campaign`` was last run, or ``None`` when it never was."""
        cursor = self.db.execute(
            f"SELECT {', '.join(CAMPAIGN_COLUMNS)} FROM campaigns WHERE campaign = ? AND smoke = ?",
            (campaign, int(smoke)),
        )
        found = cursor.fetchone()
        return None if found is None else decode_campaign(dict(zip(CAMPAIGN_COLUMNS, found, strict=True)))

    # ---------------------------------------------------------------- runs
    def done(self, campaign: str, smoke: bool) -> set[Key]:
        """The (case_id, config) pairs of ``campaign`` that already have a row: jobs not to run again."""
        cursor = self.db.execute(
            "SELECT case_id, config FROM runs WHERE campaign = ? AND smoke = ?", (campaign, int(smoke))
        )
        return {(str(c), str(k)) for c, k in cursor.fetchall()}

    def forget(self, campaign: str, smoke: bool, keys: Iterable[Key]) -> int:
        """Delete the rows of ``keys`` (one transaction), so that their jobs run again; how many went."""
        with self.db:
            cursor = self.db.executemany(
                "DELETE FROM runs WHERE campaign = ? AND smoke = ? AND case_id = ? AND config = ?",
                [(campaign, int(smoke), case_id, config) for case_id, config in keys],
            )
        return cursor.rowcount

    def write_run(self, row: RunRow) -> bool:
        """Insert one row in one transaction; ``False`` (and nothing written) when its key is already there."""
        encoded = encode_row(row)
        placeholders = ", ".join("?" for _ in RUN_COLUMNS)
        cursor = self.db.execute(
            f"INSERT OR IGNORE INTO runs ({', '.join(RUN_COLUMNS)}) VALUES ({placeholders})",
            [encoded[c] for c in RUN_COLUMNS],
        )
        return cursor.rowcount == 1

    def runs(self, campaign: str | None = None, smoke: bool | None = None) -> list[RunRow]:
        """The rows, optionally of one campaign and smoke flag."""
        where: list[str] = []
        args: list[object] = []
        if campaign is not None:
            where.append("campaign = ?")
            args.append(campaign)
        if smoke is not None:
            where.append("smoke = ?")
            args.append(int(smoke))
        sql = f"SELECT {', '.join(RUN_COLUMNS)} FROM runs"
        if where:
            sql += " WHERE " + " AND ".join(where)
        sql += " ORDER BY campaign, smoke, domain, variant, case_id, config"
        return [
            decode_row(dict(zip(RUN_COLUMNS, v, strict=True))) for v in self.db.execute(sql, args).fetchall()
        ]

    def status(self) -> list[CampaignStatus]:
        """Per (campaign, smoke): how many rows, their outcomes, and the last run's command and times."""
        counts: dict[tuple[str, int], dict[str, int]] = {}
        for campaign, smoke, outcome, n in self.db.execute(
            "SELECT campaign, smoke, outcome, COUNT(*) FROM runs GROUP BY campaign, smoke, outcome"
        ):
            counts.setdefault((campaign, smoke), {})[outcome] = n
        meta = {
            (r[0], r[1]): r[2:]
            for r in self.db.execute(
                "SELECT campaign, smoke, command, started_at, finished_at, wall_s FROM campaigns"
            )
        }
        out = []
        for key in sorted(set(counts) | set(meta)):
            outcomes = counts.get(key, {})
            command, started, finished, wall = meta.get(key, (None, None, None, None))
            out.append(
                CampaignStatus(
                    key[0], bool(key[1]), sum(outcomes.values()), outcomes, command, started, finished, wall
                )
            )
        return out
