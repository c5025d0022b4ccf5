"""The supervisor's typed records: what a run returns and logs is typed, and its JSON reads back the same."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest

import flexrr
from flexrr import domains
from flexrr.cli.run_cmd import Narrator
from flexrr.supervise import loop
from flexrr.supervise.environment import SimulatedEnvironment
from flexrr.supervise.events import read_events
from flexrr.supervise.log import EventLog
from flexrr.supervise.loop import Config, Supervisor
from flexrr.supervise.noise import parse_noise
from flexrr.supervise.records import (
    Outcome,
    ReconDetails,
    Repair,
    RepairAnswer,
    RepairKind,
    ReplanDetails,
    RunSummary,
    StepRecord,
    StepStatus,
)


def _run(tmp_path: Path, events: str, reserve: float) -> tuple[loop.RunSummary, list[dict]]:  # type: ignore[type-arg]
    loaded = flexrr.load("rover", "fig6-2", "fig6-2")
    assert loaded.plan is not None
    path = domains.resolve_in(domains.resolve_domain("rover"), events, "events")
    env = SimulatedEnvironment(
        loaded.task, parse_noise(None), read_events(path, loaded.task.domain, loaded.task.problem)
    )
    log_path = tmp_path / "run.jsonl"
    log = EventLog(log_path)
    summary = Supervisor(loaded.task, loaded.plan, env, Config(reserve=reserve), log).run()
    log.close()
    return summary, [json.loads(line) for line in log_path.read_text().splitlines()]


def test_a_run_returns_typed_records_that_its_log_reads_back(tmp_path: Path) -> None:
    summary, events = _run(tmp_path, "scenario2", 0.0)
    assert summary.outcome is Outcome.SUCCESS
    recon, replan = summary.repairs
    assert recon.kind is RepairKind.RECONFIGURE and recon.answer is RepairAnswer.INFEASIBLE
    assert isinstance(recon.details, ReconDetails) and recon.details.conflict and not recon.adopted
    assert replan.kind is RepairKind.REPLAN and replan.answer is RepairAnswer.SOLVED and replan.adopted
    assert isinstance(replan.details, ReplanDetails) and replan.details.length > 0
    assert replan.predicted is not None  # the new plan's prediction, recorded in the summary as in the log
    steps = [e for e in events if e["event"] == "step"]
    logged = [r for e in steps for r in e.get("repairs", [])]
    assert [Repair.from_json(r) for r in logged] == list(summary.repairs)
    for e in steps:  # the JSON of a step is exactly what its record writes again
        record = StepRecord.from_json(e)
        assert record.as_json() == e
    assert StepRecord.from_json(steps[-1]).status is StepStatus.GOAL
    assert events[-1] == json.loads(json.dumps(summary.event_json()))


def test_proactive_records_round_trip_and_are_told(tmp_path: Path) -> None:
    summary, events = _run(tmp_path, "scenario1", 3.0)
    steps = [StepRecord.from_json(e) for e in events if e["event"] == "step"]
    assert [s.as_json() for s in steps] == [e for e in events if e["event"] == "step"]
    told: list[str] = []

    class Console:
        def print(self, text: str) -> None:
            told.append(text)

    narrate = Narrator(Console(), flexrr.load("rover", "fig6-2").task)  # type: ignore[arg-type]
    for e in events:
        narrate(e)
    assert told[0].startswith("[bold]Mission[/]") and any("goal reached" in t for t in told)
    proactive = [s.reserve for s in steps if s.reserve is not None]
    assert proactive and all(r.proactive for r in proactive)
    assert [r for r in summary.repairs if r.proactive] == proactive


@pytest.mark.parametrize("answer", list(RepairAnswer))
def test_every_answer_survives_its_json(answer: RepairAnswer) -> None:
    repair = Repair(RepairKind.RECONFIGURE, answer, 0.5, 0.25, ReconDetails(1, True, ("(a)",), 3, None))
    doc = json.loads(json.dumps(repair.as_json()))
    assert doc["answer"] == answer.value and doc["variables"] == 3 and doc["constraints"] is None
    assert "plan" not in doc and Repair.from_json(doc) == repair


def test_the_run_loop_is_made_of_named_steps() -> None:
    tree = ast.parse(Path(loop.__file__).read_text(encoding="utf-8"))
    sizes = {n.name: n.end_lineno - n.lineno + 1 for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}  # type: ignore[operator]
    assert sizes["run"] <= 20 and max(sizes.values()) <= 80, sizes
    assert {"sense", "step", "execute", "repair", "finish"} <= set(sizes)


def test_an_older_log_reads_back_into_the_same_json() -> None:
    """``tests/data/demo-run.jsonl`` was written before the typed records: its lines come back byte for byte."""
    path = Path(__file__).parent / "data" / "demo-run.jsonl"
    lines = path.read_text(encoding="utf-8").splitlines()
    for line in lines:
        event = json.loads(line)
        if event["event"] == "step":
            again = StepRecord.from_json(event).as_json()
        elif event["event"] == "summary":
            again = RunSummary.from_json(event).event_json()
        else:
            continue
        assert json.dumps(again, sort_keys=True) == line
