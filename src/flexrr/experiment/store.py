"""The results database (SQLite, one file): the ``campaigns`` and ``runs`` tables and how rows get in.

The schema is the contract between the campaign engine and ``flexrr
figures``: one ``runs`` row per (campaign, smoke, case, configuration),
written once, when its job ends, in its own transaction. The database is in
WAL mode, so a campaign killed at any moment — even by SIGKILL of the main
process — leaves every committed row intact, and a restart with the same
command skips the jobs whose row exists (:meth:`Store.done`).

Only the process that runs the campaign writes; workers return their rows to
it (SQLite is not a database to write from many machines at once).
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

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
"""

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


def encode_row(row: Mapping[str, Any]) -> dict[str, Any]:
    """A row ready for ``INSERT``: JSON columns as text, booleans as 0/1, unknown keys rejected."""
    unknown = set(row) - set(RUN_COLUMNS)
    if unknown:
        raise ValueError(f"not columns of runs: {', '.join(sorted(unknown))}")
    out: dict[str, Any] = {c: row.get(c) for c in RUN_COLUMNS}
    for column in JSON_COLUMNS:
        value = out[column]
        if value is not None and not isinstance(value, str):
            out[column] = json.dumps(value, sort_keys=True)
    for column, value in out.items():
        if isinstance(value, bool):
            out[column] = int(value)
    if out["finished_at"] is None:
        out["finished_at"] = now()
    return out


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
        # autocommit mode (isolation_level=None): each statement, or explicit BEGIN..COMMIT, is a transaction
        self.db = sqlite3.connect(str(self.path), timeout=60.0, isolation_level=None)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        self.db.executescript(SCHEMA)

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
        """Record that a run of ``campaign`` starts (its ``finished_at`` is NULL until :meth:`finish_campaign`)."""
        self.db.execute(
            "INSERT INTO campaigns (campaign, command, smoke, budget_scale, versions, started_at, finished_at,"
            " wall_s) VALUES (?, ?, ?, ?, ?, ?, NULL, NULL) ON CONFLICT (campaign, smoke) DO UPDATE SET"
            " command = excluded.command, budget_scale = excluded.budget_scale, versions = excluded.versions,"
            " started_at = excluded.started_at, finished_at = NULL, wall_s = NULL",
            (campaign, command, int(smoke), budget_scale, json.dumps(dict(versions), sort_keys=True), now()),
        )

    def finish_campaign(self, campaign: str, smoke: bool, wall_s: float) -> None:
        self.db.execute(
            "UPDATE campaigns SET finished_at = ?, wall_s = ? WHERE campaign = ? AND smoke = ?",
            (now(), wall_s, campaign, int(smoke)),
        )

    def campaign_row(self, campaign: str, smoke: bool) -> dict[str, Any] | None:
        cursor = self.db.execute(
            "SELECT campaign, command, smoke, budget_scale, versions, started_at, finished_at, wall_s"
            " FROM campaigns WHERE campaign = ? AND smoke = ?",
            (campaign, int(smoke)),
        )
        found = cursor.fetchone()
        if found is None:
            return None
        names = [d[0] for d in cursor.description]
        return dict(zip(names, found, strict=True))

    # ---------------------------------------------------------------- runs
    def done(self, campaign: str, smoke: bool) -> set[Key]:
        """The (case_id, config) pairs of ``campaign`` that already have a row: jobs not to run again."""
        cursor = self.db.execute(
            "SELECT case_id, config FROM runs WHERE campaign = ? AND smoke = ?", (campaign, int(smoke))
        )
        return {(str(c), str(k)) for c, k in cursor.fetchall()}

    def write_run(self, row: Mapping[str, Any]) -> bool:
        """Insert one row in one transaction; ``False`` (and nothing written) when its key is already there."""
        encoded = encode_row(row)
        placeholders = ", ".join("?" for _ in RUN_COLUMNS)
        cursor = self.db.execute(
            f"INSERT OR IGNORE INTO runs ({', '.join(RUN_COLUMNS)}) VALUES ({placeholders})",
            [encoded[c] for c in RUN_COLUMNS],
        )
        return cursor.rowcount == 1

    def runs(self, campaign: str | None = None, smoke: bool | None = None) -> list[dict[str, Any]]:
        """Rows as dicts, JSON columns decoded; optionally of one campaign and smoke flag."""
        where: list[str] = []
        args: list[Any] = []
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
        out = []
        for values in self.db.execute(sql, args).fetchall():
            row = dict(zip(RUN_COLUMNS, values, strict=True))
            for column in JSON_COLUMNS:
                if row[column] is not None:
                    row[column] = json.loads(row[column])
            out.append(row)
        return out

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


def keys_of(rows: Iterable[Mapping[str, Any]]) -> list[Key]:
    return [(str(r["case_id"]), str(r["config"])) for r in rows]
