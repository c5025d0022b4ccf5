"""The terrain simulator, ActiveSupervision (Alg. 10-11), FLEX-RR + ActS (§9.5.2) and the §9.6 campaign."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from flexrr.acts.acts import ActS, speed_of
from flexrr.acts.knowledge import load_knowledge
from flexrr.acts.supervision import ActsOptions, TerrainRun, supervise_run
from flexrr.cli.main import main
from flexrr.errors import UsageError
from flexrr.experiment.acts import acts_job, acts_jobs, acts_summary, example_drive, rover_invariant
from flexrr.experiment.cases import Selection
from flexrr.experiment.params import ActsParams
from flexrr.experiment.row import ActsStats, DriveResult, RowOutcome
from flexrr.terrain import store
from flexrr.terrain.dem import Terrain, generate_nominal, real_map
from flexrr.terrain.missions import find_missions, random_sites
from flexrr.terrain.paths import PathPlanner
from flexrr.terrain.rover import Drive, Profile

KB = load_knowledge("rover")
MODALITIES = ["safe", "cruise", "agile"]
SPEEDS = {m: speed_of(KB, "drive", m) for m in MODALITIES}


def _acts() -> ActS:
    return ActS(KB, "drive", MODALITIES, rover_invariant())


# ------------------------------------------------------------------ terrain


def test_maps_are_deterministic_and_the_noise_has_its_sigma() -> None:
    a, b = generate_nominal(4, 64), generate_nominal(4, 64)
    assert np.array_equal(a, b) and not np.array_equal(a, generate_nominal(5, 64))
    real = real_map(a, 0.12, 9)
    assert np.array_equal(real, real_map(a, 0.12, 9))
    assert abs(float(np.std(real - a)) - 0.12) < 1e-9  # Gaussian per cell with σ = 12 cm
    # spatially correlated: neighbouring cells' errors are alike
    e = real - a
    assert np.corrcoef(e[:, :-1].ravel(), e[:, 1:].ravel())[0, 1] > 0.5


def test_path_planner_reachability_distance_and_walls() -> None:
    flat = np.zeros((40, 40))
    planner = PathPlanner(flat, 1.0)
    check = planner.check((5, 5), (5, 35), 1.0)
    assert check.reachable and check.invariant_ok and abs(check.length_m - 30.0) < 1e-6
    wall = flat.copy()
    wall[:, 20] = 50.0  # a cliff across the map: impassable
    blocked = PathPlanner(wall, 1.0).check((5, 5), (5, 35), 1.0)
    assert not blocked.reachable


def test_missions_have_their_class() -> None:
    nominal = generate_nominal(7, 160)
    terrain = Terrain(nominal, 1.0, random_sites(nominal.shape, 14, np.random.default_rng(7)))
    missions = find_missions(terrain, SPEEDS["cruise"], {"easy": 3, "difficult": 3})
    assert missions
    for m in missions:
        assert (m.hazard < 0.45) if m.kind == "easy" else (0.6 <= m.hazard <= 1.0)


def test_bad_terrains_are_clear_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(UsageError, match="2-D"):
        Terrain(np.zeros(10))
    with pytest.raises(UsageError, match="NaN"):
        Terrain(np.full((10, 10), np.nan))
    with pytest.raises(UsageError, match="outside"):
        Terrain(np.zeros((10, 10)), 1.0, {"a": (3, 12)})
    folder = tmp_path / "t"
    store.save(folder, Terrain(np.zeros((16, 16)), 1.0, {"a": (1, 1), "b": (9, 9)}), [])
    terrain, missions, _ = store.load(folder)
    assert terrain.shape == (16, 16) and terrain.sites["b"] == (9, 9) and not missions
    np.savez(folder / "terrain.npz", nominal=np.zeros(16))  # wrong shape
    assert main(["acts", "rover-acts", "fig9-6", "fig9-6", "--terrain", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "2-D" in err and "Traceback" not in err
    (folder / "terrain.npz").write_text("not a zip")
    assert main(["acts", "rover-acts", "fig9-6", "fig9-6", "--terrain", str(folder)]) == 2
    assert "not a terrain map file" in capsys.readouterr().err
    np.savez(folder / "terrain.npz", nominal=np.zeros((16, 16)))
    (folder / "missions.json").write_text('{"format": "flexrr-terrain", "sites": {"a": [1, 99]}}')
    assert main(["acts", "rover-acts", "fig9-6", "fig9-6", "--terrain", str(folder)]) == 2
    assert "outside" in capsys.readouterr().err


# ------------------------------------------------------------------ Alg. 10-11


def _bump_profile(at_m: float = 20.0) -> Profile:
    """A flat 40 m path whose roll jumps by 12° at ``at_m`` (a step no modality can take)."""
    s = np.arange(0.0, 40.0 + 1e-9, 0.05)
    roll = np.where(s >= at_m, 12.0, 0.0)
    return Profile(s, np.zeros_like(s), roll, 0.05)


@pytest.mark.parametrize("acts_on", [False, True])
def test_a_violation_aborts_in_the_tick_it_is_seen(acts_on: bool) -> None:
    run = TerrainRun(Drive(_bump_profile(), seed=1), "cruise", SPEEDS)
    record = supervise_run(run, _acts(), "(drive r1 a b)", {}, ActsOptions(enabled=acts_on))
    assert record.outcome == "aborted" and run.aborted
    assert record.violation is not None and "roll-derivative" in record.violation
    last = record.samples[-1]
    assert abs(last.droll) > 5 and all(abs(s.droll) <= 5 for s in record.samples[:-1])
    assert last.t == 20.0  # the first sample past the step, at 1 m/s: no tick after it
    assert record.progress == pytest.approx(0.5)  # how far it got


def test_same_seed_same_trace() -> None:
    a, b = (example_drive(True, noise_cm=12.0, seed=3) for _ in range(2))
    assert a.as_json(0) == b.as_json(0)
    assert a.as_json(0) != example_drive(True, noise_cm=12.0, seed=4).as_json(0)


def test_fig_9_7_in_kind() -> None:
    """On the running example's drive: ActS off aborts on the roll derivative, ActS on slows down and completes."""
    off, on = example_drive(False), example_drive(True)
    assert off.outcome == "aborted" and "roll-derivative" in str(off.violation) and off.progress < 1
    assert on.outcome == "completed" and on.progress == 1.0
    hazards = [c for c in on.chronicles if c[1] == "hazardous-terrain"]
    assert hazards and hazards[0][2] == "slow-down"
    assert on.switches[0][1:] == ("cruise", "safe") and on.switches[0][0] == hazards[0][0]
    assert max(abs(s.droll) for s in on.samples) <= 5.0
    doc = on.as_json(0)
    assert {
        "kind",
        "step",
        "action",
        "limit",
        "samples",
        "chronicles",
        "switches",
        "outcome",
        "progress",
    } <= set(doc)
    assert doc["kind"] == "acts" and doc["limit"] == {"pitch-derivative": 5.0, "roll-derivative": 5.0}
    assert set(doc["samples"][0]) == {"t", "pitch", "roll", "dpitch", "droll", "modality"}


# ------------------------------------------------------------------ §9.5.2 through flexrr run --acts


def _run(tmp_path: Path, situation: str) -> tuple[int, list[dict[str, object]]]:
    log = tmp_path / f"{situation}.jsonl"
    code = main(
        [
            "run",
            "rover-acts",
            "fig9-6",
            "fig9-6",
            "--acts",
            "--terrain",
            situation,
            "--reserve",
            "0",
            "--log",
            str(log),
        ]
    )
    return code, [json.loads(line) for line in log.read_text().splitlines()]


def _time(event: dict[str, object]) -> float:
    observed = event["observed"]
    assert isinstance(observed, dict)
    return float(observed["fluents"]["(time)"])


def test_situation_a_delay_then_reconfiguration(tmp_path: Path) -> None:
    code, events = _run(tmp_path, "situation-a")
    assert code == 0
    acts = [e for e in events if e.get("event") == "acts"]
    assert len(acts) == 1 and acts[0]["outcome"] == "completed" and acts[0]["switches"]
    after = next(e for e in events if e.get("event") == "step" and e["executed"] == 1 and "repairs" in e)
    delay = _time(after) - 93.0
    assert 8.0 <= delay <= 12.0  # ActS's slow-down: 102 → about 112, over the bound of 107
    assert after["status"] == "partially-valid"
    (repair,) = after["repairs"]  # type: ignore[misc]
    assert repair["kind"] == "reconfigure" and repair["answer"] == "reconfigured" and repair["changed"] == 1
    assert "(tp r1 b) @lr" in repair["plan"]
    final = events[-1]["final_state"]["fluents"]["(time)"]  # type: ignore[index]
    assert final == pytest.approx(_time(after) + 2.0) and final < 107  # about 105


def test_situation_b_no_reconfiguration_then_replan(tmp_path: Path) -> None:
    code, events = _run(tmp_path, "situation-b")
    assert code == 1
    after = next(e for e in events if e.get("event") == "step" and e["executed"] == 1)
    assert 18.0 <= _time(after) - 93.0 <= 24.0  # about 122 predicted
    kinds = [(r["kind"], r["answer"]) for r in after["repairs"]]  # type: ignore[union-attr]
    assert kinds[0] == ("reconfigure", "infeasible") and kinds[1][0] == "replan"


# ------------------------------------------------------------------ commands and the campaign


def test_terrain_generate_and_acts_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "terrain"
    assert (
        main(["terrain", "generate", "--seed", "3", "--size", "128", "--missions", "2", "-o", str(out)]) == 0
    )
    assert (out / "preview.png").stat().st_size > 1000
    _, missions, _ = store.load(out)
    assert missions
    m = missions[0]
    capsys.readouterr()
    code = main(
        [
            "acts",
            "rover-acts",
            str(out / f"{m.name}.pddl"),
            str(out / f"{m.name}.plan"),
            "--terrain",
            str(out),
            "--json",
        ]
    )
    doc = json.loads(capsys.readouterr().out)
    assert code == (0 if doc["outcome"] == "success" else 1)
    assert doc["drives"] == 1 and 0 <= doc["progress"] <= 1 and 0 <= doc["slowed"] <= 1
    assert main(["terrain", "generate", "--size", "4", "-o", str(out)]) == 2


def test_campaign_jobs_and_summary() -> None:
    jobs = acts_jobs(Selection(smoke=False))
    assert len(jobs) == 6 * 8 * 2 * 2 and sum(j.params_as(ActsParams).drives for j in jobs) == 3840
    assert len({j.key for j in jobs}) == len(jobs)
    smoke = [
        j
        for j in acts_jobs(Selection(smoke=True, limit=2))
        if j.noise_level == 0.15 and j.variant == "difficult"
    ]
    rows = [acts_job(j) for j in smoke]
    assert all(isinstance(r.stats, ActsStats) for r in rows)
    off, on = (r.stats.drives for r in rows if isinstance(r.stats, ActsStats))
    assert len(off) == len(on) == 2
    assert [d.mission for d in off] == [d.mission for d in on]  # paired: the same drives
    assert all(d.slowed == 0 for d in off)
    (table, claims) = acts_summary(rows).tables
    assert {r["config"] for r in table.rows} == {"acts-off", "acts-on"} and len(claims.rows) == 1


def test_fig_9_8_from_the_database(tmp_path: Path) -> None:
    from flexrr.experiment.store import Store
    from flexrr.figures.acts import draw

    db = tmp_path / "r.sqlite"
    with Store(db) as s:
        for job in acts_jobs(Selection(smoke=True)):
            ok = job.config == "acts-on" or job.variant == "easy"
            drive = DriveResult(
                "m", 10.0, 0.1, ok, 1.0 if ok else 0.5, 0.1 if job.config == "acts-on" else 0, None, 9.0, 0
            )
            s.write_run(replace(job.row(RowOutcome.DONE), stats=ActsStats((drive,) * 5)))
    files, skipped = draw(db, tmp_path)
    assert [f.name for f in files] == ["fig9-7.png", "fig9-8.png"] and not skipped
    assert (tmp_path / "fig9-8.png").read_bytes().startswith(b"\x89PNG")


@pytest.mark.parametrize("heuristic", ["most-room", "closest"])
def test_heuristics_of_section_9_4_2_run(heuristic: str, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["acts", "rover-acts", "fig9-6", "fig9-6", "--terrain", "situation-a", "--noise-cm", "0"]
    assert main([*args, "--heuristic", heuristic, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["switches"] == 2 and doc["final_state"]["fluents"]["(time)"] < 107
