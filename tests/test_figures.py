"""``flexrr figures``: PNGs and index.html from a results database (issue #7).

The fixture writes a small database by hand, with the contract's schema
and realistic rows for all four campaigns (competence, scaling, optimise,
kernel-replanning), so these tests do not depend on running a campaign.
"""

from __future__ import annotations

import json
import random
import re
import sqlite3
import statistics
from pathlib import Path
from typing import Any

import pytest

from conftest import run_cli
from flexrr.figures import render, thesis
from flexrr.figures.compare import OrderingCheck, Verdict, ordering_checks
from flexrr.figures.thesis import FIGURES, Ordering

SCHEMA = """
CREATE TABLE IF NOT EXISTS campaigns (
  campaign TEXT NOT NULL, command TEXT NOT NULL, smoke INTEGER NOT NULL, budget_scale REAL NOT NULL,
  versions TEXT NOT NULL, started_at TEXT NOT NULL, finished_at TEXT, wall_s REAL,
  PRIMARY KEY (campaign, smoke)
);
CREATE TABLE IF NOT EXISTS runs (
  campaign TEXT NOT NULL, smoke INTEGER NOT NULL, case_id TEXT NOT NULL, config TEXT NOT NULL,
  domain TEXT NOT NULL, variant TEXT NOT NULL,
  size INTEGER, seed INTEGER, noise_seed INTEGER, noise_level REAL, plan_length INTEGER,
  outcome TEXT NOT NULL, reason TEXT, cpu_s REAL, wall_s REAL,
  repairs INTEGER, reconfigurations INTEGER, replans INTEGER, repair_cpu TEXT,
  stability REAL, final_length INTEGER, optimal INTEGER, objective REAL,
  variables INTEGER, constraints INTEGER, stats TEXT, seed_info TEXT, finished_at TEXT NOT NULL,
  PRIMARY KEY (campaign, smoke, case_id, config)
);
"""

VERSIONS = {"flexrr": "0.1.0", "python": "3.11.9", "z3": "4.13.0", "highspy": "1.7.2", "platform": "Linux"}
NOW = "2026-01-01T00:00:00+00:00"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
EXPECTED_PNGS = [f.filename for f in FIGURES] + ["table7-1.png"]


def _insert(conn: sqlite3.Connection, **row: Any) -> None:
    row.setdefault("finished_at", NOW)
    cols = ", ".join(row)
    conn.execute(f"INSERT INTO runs ({cols}) VALUES ({', '.join('?' * len(row))})", tuple(row.values()))


def _campaign(conn: sqlite3.Connection, campaign: str, smoke: int, wall: float | None = 12.5) -> None:
    flag = " --smoke" if smoke else ""
    conn.execute(
        "INSERT INTO campaigns VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
        (
            campaign,
            f"flexrr bench {campaign}{flag} --db results.sqlite",
            smoke,
            0.05 if smoke else 1.0,
            json.dumps(VERSIONS),
            NOW,
            NOW if wall is not None else None,
            wall,
        ),
    )


def _competence(conn: sqlite3.Connection, rng: random.Random, smoke: int) -> None:
    _campaign(conn, "competence", smoke)
    sets = [("zenotravel", "", 6), ("driverlog", "", 6), ("rover", "medium", 5), ("rover", "hard", 4)]
    for domain, variant, n in sets:
        for k in range(n):
            case = f"{domain}{'-' + variant if variant else ''}-n{10 + k}-s{k}"
            length = rng.randint(15, 40)
            for config in ("flex-rr", "flex-r", "flex-replan"):
                repairs = rng.randint(1, 3)
                if config == "flex-replan":
                    times = [rng.uniform(0.5, 20.0) for _ in range(repairs)]
                    outcome = "timeout" if k == 0 else "success"
                    stab = rng.uniform(0.4, 0.8)
                    reconf, replans = 0, repairs
                elif config == "flex-r":
                    times = [rng.uniform(0.001, 0.2) for _ in range(repairs)]
                    outcome = "failure" if k == 1 and domain == "rover" else "success"
                    stab = rng.uniform(0.9, 1.0)
                    reconf, replans = repairs, 0
                else:
                    via = k == 1 and domain != "zenotravel"
                    times = [rng.uniform(0.001, 0.2) for _ in range(repairs)] + (
                        [rng.uniform(1, 5)] if via else []
                    )
                    outcome = "success"
                    stab = rng.uniform(0.5, 0.7) if via else rng.uniform(0.9, 1.0)
                    reconf, replans = repairs, int(via)
                done = outcome == "success"
                _insert(
                    conn,
                    campaign="competence",
                    smoke=smoke,
                    case_id=case,
                    config=config,
                    domain=domain,
                    variant=variant,
                    size=10 + k,
                    seed=k,
                    noise_seed=100 + k,
                    noise_level=0.1,
                    plan_length=length,
                    outcome=outcome,
                    reason=None if done else "no repair within the budget",
                    cpu_s=sum(times),
                    wall_s=sum(times) + 0.3,
                    repairs=len(times),
                    reconfigurations=reconf,
                    replans=replans,
                    repair_cpu=json.dumps(times) if outcome != "timeout" else None,
                    stability=stab if done else None,
                    final_length=length + rng.randint(0, 4) if done else None,
                    stats=json.dumps({"nodes": rng.randint(10, 1000)}),
                    seed_info=json.dumps({"generator": k, "noise": 100 + k}),
                )


def _buckets(conn: sqlite3.Connection, rng: random.Random, campaign: str, smoke: int) -> None:
    _campaign(conn, campaign, smoke)
    for domain, top in (("rover", 50), ("driverlog", 75)):
        for k in range(12):
            length = 1 + k * (top - 1) // 11
            case = f"{domain}-n{k + 1}-s{k}"
            for backend in ("search", "smt"):
                slow = length / top
                seconds = rng.uniform(0.01, 0.09) if slow < 0.3 else rng.uniform(0.05, 70.0 * slow)
                if seconds > 60:
                    outcome, optimal = "timeout", None
                else:
                    outcome = "infeasible" if k % 5 == 4 else "reconfigured"
                    optimal = None if campaign == "scaling" or outcome == "infeasible" else int(seconds < 20)
                _insert(
                    conn,
                    campaign=campaign,
                    smoke=smoke,
                    case_id=case,
                    config=backend,
                    domain=domain,
                    variant="",
                    size=k + 1,
                    seed=k,
                    plan_length=length,
                    outcome=outcome,
                    cpu_s=min(seconds, 60.0),
                    wall_s=min(seconds, 60.0) + 0.05,
                    optimal=optimal,
                    objective=rng.uniform(10, 100)
                    if campaign == "optimise" and outcome == "reconfigured"
                    else None,
                    variables=20 * length,
                    constraints=25 * length,
                    stats=json.dumps({"backend": backend}),
                    seed_info=json.dumps({"generator": k}),
                )


def _kernel(conn: sqlite3.Connection, rng: random.Random, smoke: int) -> None:
    _campaign(conn, "kernel-replanning", smoke)
    for variant in ("normal", "hard"):
        for p in (14, 15, 16):
            for level in (0.1, 0.5):
                case = f"zeno-{variant}-p{p}-l{level}"
                base = rng.randint(30, 60)
                for config in ("kernel", "scratch"):
                    solved = not (config == "scratch" and variant == "hard" and p == 16 and level == 0.5)
                    _insert(
                        conn,
                        campaign="kernel-replanning",
                        smoke=smoke,
                        case_id=case,
                        config=config,
                        domain="zenotravel",
                        variant=variant,
                        size=p,
                        seed=p,
                        noise_seed=int(level * 100),
                        noise_level=level,
                        plan_length=base,
                        outcome="solved" if solved else "timeout",
                        cpu_s=rng.uniform(0.05, 0.5) if config == "kernel" else rng.uniform(1.0, 30.0),
                        wall_s=1.0,
                        final_length=base + rng.randint(0, 6) if solved else None,
                        stats=json.dumps({"kernel_index": 3}),
                        seed_info=json.dumps({"noise": int(level * 100)}),
                    )


def make_db(
    path: Path,
    campaigns: tuple[str, ...] = ("competence", "scaling", "optimise", "kernel-replanning"),
    smoke: int = 0,
) -> Path:
    """A results database with realistic rows for the given campaigns."""
    rng = random.Random(7)
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA journal_mode=WAL")
    conn.executescript(SCHEMA)
    with conn:
        for campaign in campaigns:
            if campaign == "competence":
                _competence(conn, rng, smoke)
            elif campaign == "kernel-replanning":
                _kernel(conn, rng, smoke)
            else:
                _buckets(conn, rng, campaign, smoke)
    conn.close()
    return path


@pytest.fixture(scope="module")
def full(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Any]:
    base = tmp_path_factory.mktemp("figures")
    db = make_db(base / "results.sqlite")
    out = base / "out"
    return db, out, render(db, out)


def test_every_figure_is_a_png(full: tuple[Path, Path, Any]) -> None:
    _, out, result = full
    assert result.skipped == (("Fig. 9.8", "the 'acts' campaign is not in the database"),)  # Ch. 9 not in it
    for name in EXPECTED_PNGS:
        data = (out / name).read_bytes()
        assert data.startswith(PNG_MAGIC), name
        assert len(data) > 10_000, f"{name} is only {len(data)} bytes"
    assert {p.name for p in result.files} == {*EXPECTED_PNGS, "fig9-7.png", "index.html"}


def test_index_references_every_figure(full: tuple[Path, Path, Any]) -> None:
    _, out, _ = full
    page = (out / "index.html").read_text()
    for name in EXPECTED_PNGS:
        assert f"src='{name}'" in page, name
    for campaign in ("competence", "scaling", "optimise", "kernel-replanning"):
        assert f"flexrr bench {campaign} --db results.sqlite" in page
    assert "z3 4.13.0" in page
    assert "Skipped" not in page


def _stability_from_rows(db: Path) -> dict[tuple[str, str], float]:
    """Table 7.1 computed straight from the rows, independently of flexrr.figures."""
    conn = sqlite3.connect(db)
    rows = conn.execute(
        "SELECT domain, variant, config, replans, stability FROM runs "
        "WHERE campaign = 'competence' AND outcome = 'success' AND stability IS NOT NULL"
    ).fetchall()
    conn.close()
    cells: dict[tuple[str, str], list[float]] = {}
    for domain, variant, config, replans, value in rows:
        group = f"rover-{variant}" if domain == "rover" else domain
        if config in ("flex-rr", "flex-replan"):
            cells.setdefault((config, group), []).append(value)
        if config == "flex-rr" and replans:
            cells.setdefault(("via-replan", group), []).append(value)
    return {k: statistics.fmean(v) for k, v in cells.items()}


def test_table_7_1_numbers_are_computed_from_the_rows(full: tuple[Path, Path, Any]) -> None:
    db, out, _ = full
    page = (out / "index.html").read_text()
    expected = _stability_from_rows(db)
    shown = {
        (m["row"], m["group"]): float(m["value"])
        for m in re.finditer(
            r"data-row='(?P<row>[\w-]+)' data-group='(?P<group>[\w-]+)' data-value='(?P<value>[^']+)'", page
        )
    }
    assert shown.keys() == expected.keys()
    for key, value in expected.items():
        assert shown[key] == pytest.approx(value, rel=1e-12), key
        assert f"{value:.3f}" in page
    # the thesis' values stand beside ours
    assert "thesis 0.907" in page and "thesis 0.5" in page


def test_thesis_values_hold_table_7_1() -> None:
    t = thesis.TABLE_7_1
    assert t[("flex-rr", "rover-medium")].low == 0.907
    assert t[("flex-rr", "rover-hard")].low == 0.807
    assert t[("flex-rr", "driverlog")].low == 0.971
    assert t[("flex-rr", "zenotravel")].low == 0.97
    assert [t[("flex-replan", g)].low for g, _ in thesis.GROUPS] == [0.709, 0.646, 0.791, 0.50]
    assert ("via-replan", "rover-medium") not in t  # "##" in the thesis
    assert [t[("via-replan", g)].low for g in ("rover-hard", "driverlog", "zenotravel")] == [0.40, 0.85, 0.62]
    assert all("Table 7.1" in v.source for v in t.values())
    numbers = {f.number for f in FIGURES}
    assert numbers == {f"7.{k}" for k in range(2, 12)} | {f"8.{k}" for k in range(1, 5)}
    assert all(s.source for f in FIGURES for s in f.stated.values())


def test_missing_campaigns_are_reported_not_crashed(tmp_path: Path) -> None:
    db = make_db(tmp_path / "only.sqlite", campaigns=("competence",))
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("figures", "--db", str(db), "-o", str(out))
    assert code == 0, stderr
    assert "fig7-2.png" in stdout and "skipped Fig. 7.8" in stdout
    assert (out / "fig7-2.png").is_file() and (out / "table7-1.png").is_file()
    assert not (out / "fig7-8.png").exists() and not (out / "fig8-1.png").exists()
    page = (out / "index.html").read_text()
    assert page.count("not in the database") >= 3
    assert "Skipped: the 'scaling' campaign is not in the database" in page
    assert "flexrr bench kernel-replanning" in page


def test_json_lists_the_files(tmp_path: Path) -> None:
    db = make_db(tmp_path / "k.sqlite", campaigns=("kernel-replanning",))
    code, stdout, _ = run_cli("figures", "--db", str(db), "-o", str(tmp_path / "o"), "--json")
    assert code == 0
    doc = json.loads(stdout)
    names = [Path(f).name for f in doc["files"]]
    assert names == ["fig8-1.png", "fig8-2.png", "fig8-3.png", "fig8-4.png", "fig9-7.png", "index.html"]
    skipped = {s["figure"] for s in doc["skipped"]}
    assert skipped == {f"Fig. 7.{k}" for k in range(2, 12)} | {"Table 7.1", "Fig. 9.8"}
    assert doc["campaigns"] == {"kernel-replanning": "full"}


def test_full_run_preferred_unless_smoke(tmp_path: Path) -> None:
    db = make_db(tmp_path / "both.sqlite", campaigns=("competence",), smoke=0)
    conn = sqlite3.connect(db)
    with conn:
        _competence(conn, random.Random(1), smoke=1)
    conn.close()
    assert render(db, tmp_path / "a").campaigns == {"competence": False}
    assert render(db, tmp_path / "b", smoke=True).campaigns == {"competence": True}
    page = (tmp_path / "b" / "index.html").read_text()
    assert "flexrr bench competence --smoke --db results.sqlite" in page


def test_bad_database_exits_2(tmp_path: Path) -> None:
    code, _, err = run_cli("figures", "--db", str(tmp_path / "nope.sqlite"), "-o", str(tmp_path / "o"))
    assert code == 2 and "no such results database" in err
    junk = tmp_path / "junk.sqlite"
    junk.write_text("this is not sqlite, just text that is long enough to have a header" * 10)
    code, _, err = run_cli("figures", "--db", str(junk), "-o", str(tmp_path / "o"))
    assert code == 2 and "not a flexrr results database" in err
    other = tmp_path / "other.sqlite"
    conn = sqlite3.connect(other)
    conn.execute("CREATE TABLE t (x)")
    conn.close()
    code, _, err = run_cli("figures", "--db", str(other), "-o", str(tmp_path / "o"))
    assert code == 2 and "no table 'campaigns'" in err
    assert "Traceback" not in err


def test_a_reversed_ordering_is_said(tmp_path: Path) -> None:
    db = make_db(tmp_path / "rev.sqlite", campaigns=("competence",))
    conn = sqlite3.connect(db)
    with conn:
        conn.execute("UPDATE runs SET stability = 0.1 WHERE config = 'flex-rr' AND domain = 'zenotravel'")
    conn.close()
    render(db, tmp_path / "o")
    page = (tmp_path / "o" / "index.html").read_text()
    assert (
        "Disagrees in direction with the thesis (Table 7.1): it claims FLEX-RR keeps plans more stable than FLEX-REPLAN (zenotravel)"
        in page
    )
    # the unchanged groups agree
    assert (
        "Agrees with the thesis (Table 7.1): FLEX-RR keeps plans more stable than FLEX-REPLAN (driverlog)"
        in page
    )


def test_ordering_verdicts() -> None:
    o = Ordering("Fig. 7.x", "a beats b on {backend}", "m/{backend}/a", "m/{backend}/b", "test")
    checks = ordering_checks(
        {"m/x/a": 2.0, "m/x/b": 1.0, "m/y/a": 1.0, "m/y/b": 3.0, "m/z/a": 1.0, "m/z/b": 1.0},
        ["x", "y", "z", "w"],
        [o],
    )
    verdicts = {c.greater_key: c.verdict for c in checks}
    assert verdicts == {
        "m/x/a": Verdict.AGREES,
        "m/y/a": Verdict.REVERSED,
        "m/z/a": Verdict.EQUAL,
        "m/w/a": Verdict.MISSING,
    }
    inf = OrderingCheck(o, "a", "b", float("inf"), float("inf"))
    assert inf.verdict is Verdict.EQUAL


def test_competence_beside_the_thesis_is_computed_from_the_rows(full: tuple[Path, Path, Any]) -> None:
    db, out, _ = full
    conn = sqlite3.connect(db)
    done, total = conn.execute(
        "SELECT SUM(outcome = 'success'), COUNT(*) FROM runs "
        "WHERE campaign = 'competence' AND domain = 'zenotravel' AND config = 'flex-replan'"
    ).fetchone()
    conn.close()
    page = (out / "index.html").read_text()
    row = re.search(r"<tr><td>FLEX-REPLAN competence, ZenoTravel</td><td>([^<]+)</td><td>([^<]+)</td>", page)
    assert row is not None
    assert row.group(1) == "≈ 75 %"  # the thesis (§7.2.1: about 25 % unsolved)
    assert row.group(2) == f"{100 * done / total:.3g} %"
    assert "share of cases where kernel replanning is faster (normal)" in page
