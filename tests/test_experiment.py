"""Campaigns (``flexrr bench``): smoke runs of every campaign, resume after kills, hard limits, Dask.

The default suite runs each campaign's ``--smoke`` with ``--limit 1`` and
smaller budgets, and the full ``--smoke`` of every campaign followed by
``flexrr figures`` on its database (about 1.5 minutes on two cores).
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from campaign_jobs import sleep_jobs
from conftest import run_cli
from flexrr.cli.main import main
from flexrr.errors import UsageError
from flexrr.experiment.campaign import run_campaign, summarize
from flexrr.experiment.cases import CAMPAIGNS, Selection, competence_cases, jobs_for
from flexrr.experiment.params import CompetenceParams, KernelParams, ScalingParams
from flexrr.experiment.row import KernelAttempt, KernelRepair, KernelStats, OtherStats, RowOutcome, RunRow
from flexrr.experiment.runner import LocalRunner
from flexrr.experiment.store import Store

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FLEXRR_CACHE", str(tmp_path_factory.getbasetemp() / "flexrr-cache"))


def bench(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict[str, Any]]:
    code = main(["bench", *args, "--json", "--quiet"])
    out = capsys.readouterr().out
    return code, json.loads(out) if out.strip() else {}


def rows(db: Path, campaign: str | None = None) -> list[RunRow]:
    with Store(db) as store:
        return store.runs(campaign)


# ---------------------------------------------------------------------------------------- smoke runs

LIMITED = ("--smoke", "--limit", "1", "--budget-scale", "0.4", "--workers", "2")


@pytest.fixture(scope="module")
def smoke_db(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, tuple[int, dict[str, Any]]]]:
    """Every campaign's limited smoke run into one database: (path, campaign → (exit code, JSON summary))."""
    db = tmp_path_factory.mktemp("smoke") / "results.sqlite"
    os.environ["FLEXRR_CACHE"] = str(tmp_path_factory.getbasetemp() / "flexrr-cache")
    out: dict[str, tuple[int, dict[str, Any]]] = {}
    for campaign in CAMPAIGNS:
        import io
        from contextlib import redirect_stdout

        buffer = io.StringIO()
        with redirect_stdout(buffer):
            code = main(["bench", campaign, *LIMITED, "--db", str(db), "--json", "--quiet"])
        out[campaign] = (code, json.loads(buffer.getvalue()))
    return db, out


@pytest.mark.parametrize("campaign", CAMPAIGNS)
def test_limited_smoke_completes(
    campaign: str, smoke_db: tuple[Path, dict[str, tuple[int, dict[str, Any]]]]
) -> None:
    db, results = smoke_db
    code, doc = results[campaign]
    assert code == 0, doc
    assert doc["complete"] and doc["errors"] == 0
    mine = rows(db, campaign)
    assert len(mine) == doc["jobs"] > 0
    keys = {r.key for r in mine}
    assert len(keys) == len(mine)
    with Store(db) as store:
        meta = store.campaign_row(campaign, True)
    assert meta is not None and meta.finished_at is not None and meta.wall_s > 0
    assert "--smoke" in meta.command and meta.versions["python"]
    assert doc["summary"]["tables"] and doc["summary"]["tables"][0]["rows"]


def test_competence_rows_are_real(smoke_db: tuple[Path, dict[str, tuple[int, dict[str, Any]]]]) -> None:
    db, _ = smoke_db
    competence = rows(db, "competence")
    assert {r.config for r in competence} == {"flex-rr", "flex-r", "flex-replan"}
    assert {r.domain for r in competence} == {"zenotravel", "driverlog", "rover"}
    assert {r.variant for r in competence if r.domain == "rover"} == {"medium", "hard"}
    for r in competence:
        assert r.outcome in ("success", "failure", "timeout"), r
        assert r.plan_length > 0 and r.noise_seed is not None and r.seed_info["noise"]
        # every case is partially valid at least once, so every configuration faces at least one repair
        assert r.outcome == "timeout" or r.repairs >= 1, r
        if r.outcome == "success":
            assert 0.0 <= r.stability <= 1.0
            assert len(r.repair_cpu) == r.repairs
            assert r.cpu_s == pytest.approx(sum(r.repair_cpu), abs=1e-6)
            assert r.final_length > 0
        if r.config == "flex-r":
            assert r.replans == 0
        if r.config == "flex-replan":
            assert r.reconfigurations == 0


def test_scaling_and_kernel_rows_are_real(
    smoke_db: tuple[Path, dict[str, tuple[int, dict[str, Any]]]],
) -> None:
    db, _ = smoke_db
    for campaign in ("scaling", "optimise"):
        for r in rows(db, campaign):
            assert r.config in ("auto", "search", "smt", "milp")
            assert r.outcome in ("reconfigured", "infeasible", "already-valid", "timeout"), r
            if r.outcome == "reconfigured":
                assert r.variables > 0 and r.constraints > 0 and r.cpu_s >= 0
            if campaign == "optimise" and r.outcome == "reconfigured":
                assert r.optimal in (0, 1) and r.objective is not None
    kernel = rows(db, "kernel-replanning")
    assert {r.config for r in kernel} == {"kernel", "kernel+", "scratch"}
    for r in kernel:
        assert r.outcome in ("solved", "unsolved", "timeout"), r
        assert isinstance(r.stats, KernelStats), r
        failed_at = r.stats.failed_at
        if r.outcome == "solved" and failed_at is not None:
            assert r.final_length == failed_at + (r.stats.repair_length or 0)


def test_status_lists_campaigns(
    smoke_db: tuple[Path, dict[str, tuple[int, dict[str, Any]]]], capsys: pytest.CaptureFixture[str]
) -> None:
    db, _ = smoke_db
    code = main(["bench", "status", "--db", str(db), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0
    assert {d["campaign"] for d in doc} == set(CAMPAIGNS)
    assert all(d["smoke"] and d["rows"] > 0 and d["finished_at"] for d in doc)


def test_full_smokes_and_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "results.sqlite"
    for campaign in CAMPAIGNS:
        code, doc = bench(capsys, campaign, "--smoke", "--db", str(db), "--workers", "2")
        assert code == 0 and doc["complete"], doc
        assert len(rows(db, campaign)) == doc["jobs"]
    code = main(["figures", "--db", str(db), "--smoke", "-o", str(tmp_path / "figures")])
    assert code == 0
    assert (tmp_path / "figures" / "index.html").is_file()
    assert len(list((tmp_path / "figures").glob("*.png"))) >= 10


# ---------------------------------------------------------------------------------------- resume and limits


def test_worker_killed_and_campaign_interrupted_resume_with_every_job_once(tmp_path: Path) -> None:
    db = tmp_path / "kill.sqlite"
    jobs = sleep_jobs(8, 0.4)
    runner = LocalRunner(2)
    killed: list[int] = []

    def kill_one_then_interrupt(row: RunRow, done: int, total: int) -> None:
        if not killed:
            pids = runner.worker_pids()
            assert pids
            os.kill(pids[0], signal.SIGKILL)  # a worker dies in the middle of a job
            killed.append(pids[0])
        elif done >= 4:
            raise KeyboardInterrupt  # Ctrl-C in the middle of the campaign

    with Store(db) as store, pytest.raises(KeyboardInterrupt):
        run_campaign("test", Selection(), store, runner, "test", kill_one_then_interrupt, jobs)
    partial = rows(db)
    assert 4 <= len(partial) < len(jobs)
    with Store(db) as store:
        result = run_campaign("test", Selection(), store, LocalRunner(2), "test", None, jobs)
        assert result.complete and result.skipped == len(partial)
    final = rows(db)
    assert sorted(r.case_id for r in final) == sorted(j.case_id for j in jobs)
    assert all(r.outcome == "success" for r in final)  # the killed worker's job ran again


def _workers_of(pid: int) -> list[int]:
    """Live processes started as workers of the campaign process ``pid`` (from their environment)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            env = (entry / "environ").read_bytes().split(b"\0")
            state = (entry / "stat").read_text().split(") ", 1)[1].split()[0]
        except OSError:
            continue
        if f"FLEXRR_WORKER_PARENT={pid}".encode() in env and state != "Z":
            found.append(int(entry.name))
    return found


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs /proc")
def test_campaign_process_sigkilled_resumes_without_loss_or_duplicates(tmp_path: Path) -> None:
    db = tmp_path / "sigkill.sqlite"
    command = [sys.executable, "-m", "flexrr.cli.main", "bench", "scaling", "--smoke", "--db", str(db)]
    command += ["--workers", "2", "--quiet", "--budget-scale", "0.4"]
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    done = 0
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
        if db.exists():
            try:
                with sqlite3.connect(db) as con:
                    done = con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
            except sqlite3.OperationalError:
                continue
            if done >= 3:
                break
    assert proc.poll() is None, "the campaign ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    for _ in range(50):  # orphaned workers notice within a second and kill themselves
        if not _workers_of(proc.pid):
            break
        time.sleep(0.2)
    assert not _workers_of(proc.pid)
    before = rows(db, "scaling")
    assert len(before) >= 3
    finished = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr
    after = rows(db, "scaling")
    expected = jobs_for("scaling", Selection(smoke=True, budget_scale=0.4))
    assert sorted((r.case_id, r.config) for r in after) == sorted(j.key for j in expected)
    kept = {(r.case_id, r.config): r.finished_at for r in before}
    assert all(kept[k] == r.finished_at for r in after if (k := (r.case_id, r.config)) in kept)


def test_hard_limit_kills_a_stuck_job_and_the_campaign_goes_on(tmp_path: Path) -> None:
    stuck = sleep_jobs(1, 600.0, limit_s=1.0, prefix="stuck")
    quick = sleep_jobs(2, 0.0, prefix="quick")
    with Store(tmp_path / "limit.sqlite") as store:
        result = run_campaign("test", Selection(), store, LocalRunner(1), "test", None, stuck + quick)
        assert result.complete
        by_case = {r.case_id: r for r in store.runs("test")}
    assert by_case["stuck0"].outcome == "timeout"
    assert "hard limit" in by_case["stuck0"].reason
    assert by_case["quick0"].outcome == by_case["quick1"].outcome == "success"


def test_dask_local_cluster_runs_a_campaign(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    from flexrr.experiment.dask_runner import DaskRunner

    selection = Selection(smoke=True, domains=("driverlog",), limit=1, budget_scale=0.4)
    stuck = sleep_jobs(1, 600.0, limit_s=1.0, prefix="stuck", campaign="scaling", smoke=True)
    jobs = jobs_for("scaling", selection) + stuck
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        runner = DaskRunner(cluster.scheduler_address)
        try:
            with Store(tmp_path / "dask.sqlite") as store:
                result = run_campaign("scaling", selection, store, runner, "test --dask", None, jobs)
                stored = store.runs()
        finally:
            runner.close()
    assert result.complete and result.ran == len(jobs)
    by_key = {(r.case_id, r.config): r for r in stored}
    assert by_key[("stuck0", "sleep")].outcome == "timeout"
    scaling = [r for r in stored if r.config != "sleep"]
    assert {r.config for r in scaling} == {"auto", "search", "smt", "milp"}
    assert all(r.outcome in ("reconfigured", "infeasible", "already-valid", "timeout") for r in scaling)


# ---------------------------------------------------------------------------------------- store, suites, usage


def test_store_writes_a_row_once(tmp_path: Path) -> None:
    job = sleep_jobs(1, 0)[0]
    row = replace(
        job.row(RowOutcome.SUCCESS), stats=OtherStats({"a": 1}), repair_cpu=(0.5,), seed_info={"s": 3}
    )
    with Store(tmp_path / "s.sqlite") as store:
        assert store.write_run(row)
        assert not store.write_run(replace(row, outcome=RowOutcome.FAILURE))
        assert store.done("test", False) == {("c0", "sleep")}
        (stored,) = store.runs()
    assert stored.finished_at is not None and replace(stored, finished_at=None) == row  # read back as written
    with sqlite3.connect(tmp_path / "s.sqlite") as con:
        assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        cells = con.execute("SELECT outcome, stats, repair_cpu, smoke FROM runs").fetchone()
    assert cells == ("success", '{"a": 1}', "[0.5]", 0)  # JSON columns as JSON text, booleans as 0/1


def test_rows_cross_the_worker_pipe_as_json_and_come_back_typed() -> None:
    job = sleep_jobs(1, 0)[0]
    stats = KernelStats(
        0.5, False, 14, 3, "patched", 9, KernelRepair(2, 4, 0.1, (KernelAttempt(4, "solved", 0.1),), "")
    )
    row = replace(job.row(RowOutcome.SOLVED), campaign="kernel-replanning", stats=stats, cpu_s=0.2)
    again = RunRow.from_json(json.loads(json.dumps(row.as_json())))
    assert again == row and isinstance(again.stats, KernelStats) and again.stats.repair is not None
    assert RunRow.from_json({**row.as_json(), "stats": {"drives": 3}}).stats == OtherStats({"drives": 3})
    with pytest.raises(ValueError):
        RunRow.from_json({**row.as_json(), "outcome": "splendid"})


def test_competence_suite_counts_and_noise_condition() -> None:
    from flexrr.experiment.cases import NOISE_LEVEL, choose_noise_seed, noise_spec

    cases = competence_cases("zenotravel", limit=3)
    assert len(cases) == 3 and all(c.noise_seed is not None for c in cases)
    for case in cases:
        assert choose_noise_seed(case.generated, noise_spec("zenotravel", NOISE_LEVEL)) == (
            case.noise_seed,
            case.first_partial,
        )
    from flexrr.generate import competence_suite

    suite = competence_suite(
        "rover"
    )  # the cases the campaign takes (their noise seeds are cached once built)
    assert sum(not g.hard for g in suite) == 45 and sum(g.hard for g in suite) == 36
    some = jobs_for("competence", Selection(domains=("rover",), limit=2))
    assert len(some) == 2 * 2 * 3 and {j.variant for j in some} == {"medium", "hard"}
    assert all(15 <= (j.plan_length or 0) <= 20 for j in some)
    assert {j.config for j in some} == {"flex-rr", "flex-r", "flex-replan"}


def test_budgets_scale(capsys: pytest.CaptureFixture[str]) -> None:
    full = jobs_for("scaling", Selection(domains=("driverlog",), limit=1))
    half = jobs_for("scaling", Selection(domains=("driverlog",), limit=1, budget_scale=0.5))
    assert (
        full[0].params_as(ScalingParams).budget_s == 60.0
        and half[0].params_as(ScalingParams).budget_s == 30.0
    )
    smoke = jobs_for("kernel-replanning", Selection(smoke=True))
    assert {j.params_as(KernelParams).scratch_budget_s for j in smoke} == {170.0 * 0.05}


def test_bad_usage_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = str(tmp_path / "x.sqlite")
    assert main(["bench", "competence", "--budget-scale", "-1", "--db", db]) == 2
    assert main(["bench", "scaling", "--domains", "mars", "--db", db]) == 2
    assert main(["bench", "status", "--db", str(tmp_path / "missing.sqlite")]) == 2
    jobs = sleep_jobs(1, 0.0)
    with Store(db) as store:
        run_campaign("test", Selection(), store, LocalRunner(1), "test", None, jobs)
        with pytest.raises(UsageError, match="same --budget-scale"):  # rows of other budgets are not mixed in
            run_campaign("test", Selection(budget_scale=0.5), store, LocalRunner(1), "test", None, jobs)
    assert main(["bench", "everything"]) == 2  # a usage error is a status, not an exception
    assert "error" in capsys.readouterr().err


def test_summary_of_competence_rows_checks_the_targets() -> None:
    def row(config: str, repair_cpu: tuple[float, ...], stability: float) -> RunRow:
        return RunRow(
            "competence", False, "a", config, "zenotravel", "", RowOutcome.SUCCESS,
            repair_cpu=repair_cpu, cpu_s=sum(repair_cpu), stability=stability,
        )  # fmt: skip

    summary = summarize("competence", [row("flex-rr", (0.01, 0.03), 0.98), row("flex-replan", (0.5,), 0.6)])
    (check,) = summary.tables[1].rows
    assert check["flex_rr_competence_100"] and check["stability_at_least_thesis"]
    assert check["stability_above_flex_replan"] and check["cpu_ratio_replan_over_rr"] == pytest.approx(25.0)


def test_ctrl_c_stops_cleanly_and_keeps_finished_rows(tmp_path: Path) -> None:
    db = tmp_path / "sigint.sqlite"
    command = [sys.executable, "-m", "flexrr.cli.main", "bench", "scaling", "--smoke", "--db", str(db)]
    command += ["--workers", "1", "--quiet", "--budget-scale", "0.4"]
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen(
        command,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # a test run started in the background inherits SIGINT ignored: give the campaign a terminal's Ctrl-C
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
        try:
            with sqlite3.connect(db) as con:
                if con.execute("SELECT COUNT(*) FROM runs").fetchone()[0] >= 1:
                    break
        except sqlite3.OperationalError:
            continue
    assert proc.poll() is None, "the campaign ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "the same command resumes" in err
    assert 1 <= len(rows(db, "scaling")) < len(jobs_for("scaling", Selection(smoke=True)))
    for _ in range(50):
        if not _workers_of(proc.pid):
            break
        time.sleep(0.2)
    assert not _workers_of(proc.pid)


def test_a_rerun_with_nothing_to_do_keeps_the_recorded_times(tmp_path: Path) -> None:
    db = tmp_path / "again.sqlite"
    jobs = sleep_jobs(2, 0.2)
    with Store(db) as store:
        first = run_campaign("test", Selection(), store, LocalRunner(1), "test first", None, jobs)
        recorded = store.campaign_row("test", False)
    assert first.complete and recorded is not None and recorded.wall_s >= 0.2
    with Store(db) as store:
        again = run_campaign("test", Selection(), store, LocalRunner(1), "test again", None, jobs)
        after = store.campaign_row("test", False)
    assert again.complete and again.ran == 0 and after == recorded  # the wall time is not reset to ~0
    assert recorded.finished_at is not None


def test_the_tight_suite_keeps_the_generators_bounds_under_its_own_campaign() -> None:
    from flexrr.experiment.cases import TIGHT_CAMPAIGN, stored_campaign

    tight = jobs_for("competence", Selection(domains=("zenotravel",), limit=1, suite="tight"))
    slack = jobs_for("competence", Selection(domains=("zenotravel",), limit=1))
    assert (
        tight
        and {j.campaign for j in tight} == {TIGHT_CAMPAIGN}
        and {j.campaign for j in slack} == {"competence"}
    )
    assert all(
        j.params_as(CompetenceParams).bounds == () and j.params_as(CompetenceParams).suite == "tight"
        for j in tight
    )
    assert all(j.params_as(CompetenceParams).bounds for j in slack)  # the slack suite re-draws them
    assert jobs_for(TIGHT_CAMPAIGN, Selection(domains=("zenotravel",), limit=1)) == tight  # resumable by name
    with pytest.raises(ValueError, match="only the competence campaign"):
        stored_campaign("scaling", "tight")
    code, _, err = run_cli("bench", "scaling", "--suite", "tight", "--smoke", "--db", "unused.sqlite")
    assert code == 2 and "only the competence campaign" in err
