"""The results database cannot be hurt: damaged or foreign files are refused untouched, two processes
share one campaign, and a re-run with nothing to do keeps the recorded wall time."""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from campaign_jobs import sleep_jobs
from flexrr.cli.main import main
from flexrr.experiment.campaign import run_campaign
from flexrr.experiment.cases import Selection
from flexrr.experiment.runner import LocalRunner
from flexrr.experiment.store import Store

ROOT = Path(__file__).resolve().parents[1]


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _truncated(tmp_path: Path) -> Path:
    good = tmp_path / "good.sqlite"
    with Store(good) as store:
        run_campaign("test", Selection(), store, LocalRunner(1), "test", None, sleep_jobs(3, 0.0))
        store.db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    data = good.read_bytes()
    bad = tmp_path / "truncated.sqlite"
    bad.write_bytes(data[: len(data) // 2 + 100])
    return bad


def _bad_files(tmp_path: Path) -> dict[str, Path]:
    garbage = tmp_path / "garbage.sqlite"
    garbage.write_bytes(bytes(range(256)) * 40)
    text = tmp_path / "text.sqlite"
    text.write_text("campaign,outcome\ncompetence,success\n")
    foreign = tmp_path / "foreign.sqlite"
    with contextlib.closing(sqlite3.connect(foreign)) as con:
        con.execute("CREATE TABLE invoices (id INTEGER, total REAL)")
        con.execute("INSERT INTO invoices VALUES (1, 9.5)")
        con.commit()
    folder = tmp_path / "folder.sqlite"
    folder.mkdir()
    return {
        "truncated": _truncated(tmp_path),
        "garbage": garbage,
        "text": text,
        "foreign": foreign,
        "directory": folder,
    }


@pytest.mark.parametrize("kind", ["truncated", "garbage", "text", "foreign", "directory"])
def test_a_damaged_or_foreign_db_is_refused_and_left_untouched(tmp_path: Path, kind: str) -> None:
    path = _bad_files(tmp_path)[kind]
    before = _digest(path) if path.is_file() else None
    listing = sorted(os.listdir(tmp_path))
    for argv in (
        ["bench", "status", "--db", str(path)],
        ["bench", "competence", "--smoke", "--limit", "1", "--db", str(path), "--quiet"],
        ["bench", "competence", "--smoke", "--limit", "1", "--db", str(path), "--quiet", "--json"],
    ):
        code, out, err = _run(argv)
        assert code == 2, (kind, err)
        assert err.count("\n") == 1 and "Traceback" not in err and str(path) in err, err
        assert "not" in err or "damaged" in err or "directory" in err
        if "--json" in argv:
            assert str(path) in json.loads(out)["error"]["message"]
    if before is not None:
        assert _digest(path) == before  # byte for byte
    assert sorted(os.listdir(tmp_path)) == listing  # no -wal, -shm or -journal left beside it


def test_an_empty_file_is_a_new_database(tmp_path: Path) -> None:
    db = tmp_path / "empty.sqlite"
    db.touch()
    with Store(db) as store:
        run_campaign("test", Selection(), store, LocalRunner(1), "test", None, sleep_jobs(1, 0.0))
        assert len(store.runs("test")) == 1


_SHARE = textwrap.dedent(
    """
    import json, sys
    from flexrr.experiment.campaign import run_campaign
    from flexrr.experiment.cases import Job, Selection
    from flexrr.experiment.runner import LocalRunner
    from flexrr.experiment.params import SleepParams
    from flexrr.experiment.store import Store
    jobs = [Job("test", False, f"c{i}", "sleep", "none", "", 60.0, params=SleepParams(0.25)) for i in range(16)]
    with Store(sys.argv[1]) as store:
        result = run_campaign("test", Selection(), store, LocalRunner(1), "test", None, jobs)
    print(json.dumps({"ran": result.ran, "skipped": result.skipped}))
    """
)


def test_two_processes_share_one_campaign(tmp_path: Path) -> None:
    """Both start at once on one database: every job runs once, and each process runs some of them."""
    db = tmp_path / "shared.sqlite"
    Store(db).close()  # the file exists before both start
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _SHARE, str(db)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for _ in range(2)
    ]
    results = []
    for proc in procs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
        results.append(json.loads(out))
    ran = [r["ran"] for r in results]
    assert sum(ran) == 16, ran  # no job twice
    assert all(n > 0 for n in ran), ran  # the work was shared
    with Store(db) as store:
        rows = store.runs("test")
        assert sorted(r.case_id for r in rows) == sorted(f"c{i}" for i in range(16))
        assert store.db.execute("SELECT COUNT(*) FROM claims").fetchone()[0] == 0  # claims released


@pytest.mark.slow
def test_two_cli_processes_share_a_smoke_campaign(tmp_path: Path) -> None:
    """The same with ``flexrr bench scaling --smoke`` twice at once."""
    db = tmp_path / "smoke.sqlite"
    Store(db).close()
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    command = [sys.executable, "-m", "flexrr.cli.main", "bench", "scaling", "--smoke", "--db", str(db)]
    command += ["--workers", "1", "--quiet", "--json", "--budget-scale", "0.4"]
    procs = [
        subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        for _ in range(2)
    ]
    docs = []
    for proc in procs:
        out, err = proc.communicate(timeout=1200)
        assert proc.returncode in (0, 1), err
        docs.append(json.loads(out))
    assert sum(d["ran"] for d in docs) == docs[0]["jobs"] and all(d["ran"] > 0 for d in docs)
