"""Plans in the IPC/VAL form: ``flexrr plan --ipc`` and ``flexrr run --log F --ipc``."""

from __future__ import annotations

import json
from pathlib import Path

import flexrr
from conftest import run_cli, run_json
from flexrr.lang.planfile import parse_plan_text
from flexrr.simulate.predict import predict
from flexrr.task.plan import bind_plan, ipc_plan_text


def test_plan_ipc_writes_flattened_names_that_bind_back(tmp_path: Path) -> None:
    out = tmp_path / "plan.txt"
    code, stdout, _ = run_cli("plan", "rover", "fig6-2", "--ipc", "--quiet", "-o", str(out))
    assert code == 0
    steps = [line for line in stdout.splitlines() if line.startswith("(")]
    assert steps and all("@" not in s for s in steps)
    assert any(s.startswith("(drive_") for s in steps)  # a modality in the name, as flexrr flatten names it
    loaded = flexrr.load("rover", "fig6-2")
    plan = bind_plan(loaded.task, parse_plan_text(out.read_text()))
    assert predict(loaded.task, plan).valid


def test_ipc_text_of_a_plan_round_trips() -> None:
    loaded = flexrr.load("zenotravel", "fig6-7", "fig6-7")
    assert loaded.plan is not None
    text = ipc_plan_text(loaded.plan)
    assert text.splitlines()[5] == "(fly_zoom f1 a2 a3)"
    assert bind_plan(loaded.task, parse_plan_text(text)) == loaded.plan


def test_run_log_ipc_gives_every_plan_in_ipc_form(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    code, _ = run_json(
        "run",
        "zenotravel",
        "fig6-7",
        "fig6-7",
        "--events",
        "fig6-8",
        "--reserve",
        "0",
        "--log",
        str(log),
        "--ipc",
    )
    assert code == 0
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert events[0]["plan_ipc"].splitlines()[5] == "(fly_zoom f1 a2 a3)"
    repairs = [r for e in events if e["event"] == "step" for r in e.get("repairs", []) if "plan" in r]
    assert repairs and repairs[0]["plan_ipc"].splitlines()[5] == "(fly_cruise f1 a2 a3)"
    plain = tmp_path / "plain.jsonl"
    run_json(
        "run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-8", "--reserve", "0", "--log", str(plain)
    )
    assert "plan_ipc" not in plain.read_text()  # additive: without --ipc the log is as before
