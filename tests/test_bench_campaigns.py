"""The bench scripts' campaigns: planner and scaling jobs, their rows, resuming, and the worker's tree kill."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from flexrr.experiment import planner_bench as pb
from flexrr.experiment import reserve_bench
from flexrr.experiment import scaling_bench as sb
from flexrr.experiment.campaign import run_campaign
from flexrr.experiment.cases import Selection
from flexrr.experiment.jobs import run_job
from flexrr.experiment.params import CompetenceParams
from flexrr.experiment.row import PlannerStats, RowOutcome, RunRow
from flexrr.experiment.runner import LocalRunner
from flexrr.experiment.store import Store
from flexrr.experiment.worker import kill_tree


def test_either_types_become_named_supertypes() -> None:
    text = "(define (domain d) (:types person aircraft - movable city) (:predicates (at ?x - (either person aircraft) ?c - city)))"
    out, names = pb.without_either(text)
    assert names == ["person-or-aircraft"]
    assert "person-or-aircraft - movable" in out and "person - person-or-aircraft" in out
    assert "either" not in out


def test_problem_sets_and_planners_are_checked() -> None:
    assert pb.problem_sets(["ipc", "gen-rover", "rovers-numeric"]) == (list(pb.IPC_DOMAINS), ["gen-rover"])
    assert pb.parse_problems("p01-p03,7") == [1, 2, 3, 7]
    with pytest.raises(ValueError, match="unknown problem set"):
        pb.problem_sets(["nowhere"])
    with pytest.raises(ValueError, match="unknown planner"):
        pb.available(["fast-downward"])


def test_a_planner_job_replays_its_plan() -> None:
    cases, why = pb.generated_cases(["gen-zenotravel"], 1, 5.0, smoke=True)
    assert why is None and len(cases) == 1
    (job,) = pb.planner_jobs(cases, ["builtin"], grace=1.0, smoke=True)
    row = run_job(job)
    run = pb.run_from_row(cases[0], replace(row, wall_s=0.1))
    assert run.outcome in ("solved", "unsolvable", "timeout"), row
    if run.solved:
        assert run.valid is True and run.length == row.final_length and (row.final_length or 0) > 0
        assert run.raw_json()["valid"] is True and run.raw_json()["prediction"] == "valid"


def test_a_killed_job_is_a_killed_run() -> None:
    case = pb.Case("ipc2002", "rovers-numeric", "p01", "", "", 5.0)
    row = RunRow(
        pb.CAMPAIGN, False, "x", "builtin", "rovers-numeric", "ipc2002", RowOutcome.TIMEOUT, wall_s=66.0
    )
    run = pb.run_from_row(case, replace(row, reason="killed"))
    assert (run.outcome, run.time_s, run.status, run.raw_json()) == (
        "killed",
        66.0,
        "killed",
        {"status": "killed", "detail": "killed"},
    )


def test_scaling_rows_are_stored_and_a_second_run_resumes(tmp_path: Path) -> None:
    choice = sb.Choice(("rover",), ("search",), 10.0, False, False, True)
    jobs = sb.scaling_bench_jobs(choice)[:2]
    with Store(tmp_path / "s.sqlite") as store:
        first = run_campaign(sb.CAMPAIGN, Selection(smoke=True), store, LocalRunner(1), "test", jobs=jobs)
        again = run_campaign(sb.CAMPAIGN, Selection(smoke=True), store, LocalRunner(1), "test", jobs=jobs)
        rows = [sb.row_of(r) for r in store.runs(sb.CAMPAIGN, True)]
    assert (first.ran, again.ran, again.skipped) == (2, 0, 2)
    assert all(r.answer in sb.ANSWERED and r.seconds > 0 and r.variables > 0 for r in rows)
    assert {sb.bucket(r.seconds, True) for r in rows} <= {name for name, _ in sb.BUCKETS}


def test_reserve_jobs_are_one_per_reserve() -> None:
    jobs = reserve_bench.reserve_jobs(Selection(domains=("zenotravel",), limit=2), [0.0, 3.0])
    assert [j.params_as(CompetenceParams).reserve for j in jobs] == [0.0, 0.0, 3.0, 3.0]
    assert len({j.key for j in jobs}) == 4 and all(j.campaign == "reserve" for j in jobs)


def test_kill_tree_reaches_a_process_in_another_session() -> None:
    code = (
        "import subprocess, sys, time\n"
        "p = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'], start_new_session=True)\n"
        "print(p.pid, flush=True)\n"
        "time.sleep(60)\n"
    )
    parent = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, start_new_session=True
    )
    assert parent.stdout is not None
    child = int(parent.stdout.readline())
    kill_tree(parent.pid)
    parent.wait(timeout=10)
    for _ in range(50):
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            break
        with open(f"/proc/{child}/stat") as f:
            if f.read().rsplit(")", 1)[1].split()[0] == "Z":
                break  # killed, waiting for init to reap it
        time.sleep(0.1)
    else:
        pytest.fail("the process in its own session survived")


def test_the_planner_summary_is_typed_and_its_document_keeps_its_keys() -> None:
    from flexrr.experiment import planner_report as report

    cases = [pb.Case("ipc2002", "zenotravel-numeric", f"p0{i}", "", "", 5.0) for i in (1, 2)]

    def run(case: pb.Case, planner: str, outcome: str, time_s: float, length: int) -> pb.Run:
        stats = PlannerStats(
            outcome if outcome != "invalid" else "solved", time_s, time_s, 3, "", length, True, "", ""
        )
        return pb.Run(case.domain, case.problem, planner, outcome, time_s, length, case.budget, stats)

    runs = [
        run(cases[0], "builtin", "solved", 0.5, 10),
        run(cases[0], "enhsp", "solved", 2.0, 12),
        run(cases[1], "builtin", "solved", 1.0, 7),
        run(cases[1], "enhsp", "unsolvable", 0.1, 0),
    ]
    summary = report.summarise(runs, cases, ["builtin", "enhsp"])
    (line,) = summary.per_domain
    assert line.coverage == {"builtin": 2, "enhsp": 1} and line.decided == {"builtin": 2, "enhsp": 1}
    assert line.versus["enhsp"].time_ratio_geomean == pytest.approx(4.0)
    assert [(r.problem, r.planner) for r in summary.refuted_unsolvable] == [("p02", "enhsp")]
    assert [d.briefs["enhsp"] for d in summary.differences] == ["unsolvable 0.1s"]
    meta = report.meta(["builtin", "enhsp"], cases, [], 1, (5.0, 5.0, 1.0), 3.0)
    doc = report.result_doc(runs, cases, ["builtin", "enhsp"], meta)
    versus = doc["summary"]["per_domain"][0]["versus"]["enhsp"]  # type: ignore[index]
    assert {"median_time_enhsp", "total_length_enhsp", "both_solved"} <= set(versus)
    assert doc["targets"] == [
        "IPC zenotravel-numeric: builtin 2/2 vs enhsp 1/2 -> target (builtin >= enhsp) met"
    ]


def test_reserve_summary_counts_solved_cases_per_reserve() -> None:
    jobs = reserve_bench.reserve_jobs(Selection(domains=("zenotravel",), limit=2), [0.0, 3.0])
    rows = {
        j.key: replace(
            j.row(RowOutcome.SUCCESS if i != 1 else RowOutcome.FAILURE),
            stability=0.9 if i != 1 else None,
            reconfigurations=1,
        )
        for i, j in enumerate(jobs)
    }
    lines = reserve_bench.summarise(jobs, rows)
    assert [(s.reserve, s.solved, s.cases, s.reconfigurations) for s in lines] == [
        (0.0, 1, 2, 2),
        (3.0, 2, 2, 2),
    ]
    assert lines[0].failed == (jobs[1].case_id.split("@")[0],) and lines[1].stability == pytest.approx(0.9)


def test_forgotten_planner_rows_run_again_and_the_others_are_kept(tmp_path: Path) -> None:
    """``bench/planner.py --rerun builtin``: the built-in rows go, the other planners' rows stay."""
    cases, _ = pb.generated_cases(["gen-zenotravel"], 1, 2.0, smoke=True)
    other = "cmd-stub"
    first = pb.planner_jobs(cases, ["builtin"], grace=1.0, smoke=True)[0].row(RowOutcome.SOLVED)
    kept = replace(first, config=other)
    with Store(tmp_path / "s.sqlite") as store:
        assert store.write_run(first) and store.write_run(kept)
        assert store.forget(pb.CAMPAIGN, True, [(first.case_id, "builtin"), ("no-such-case", "builtin")]) == 1
        assert store.done(pb.CAMPAIGN, True) == {(kept.case_id, other)}
        runs = pb.run_planners(cases, ["builtin"], 1.0, store, LocalRunner(1), smoke=True)
        assert [r.planner for r in runs] == ["builtin"]  # run again, in a worker
        assert store.done(pb.CAMPAIGN, True) == {(kept.case_id, other), (first.case_id, "builtin")}


def test_a_case_missing_a_planners_row_is_left_out_of_the_report(tmp_path: Path) -> None:
    """A row another run holds (or one removed meanwhile) leaves its case out, not a KeyError in the report."""
    cases, _ = pb.generated_cases(["gen-zenotravel", "gen-rover"], 1, 2.0, smoke=True)
    row = pb.planner_jobs(cases[:1], ["builtin"], grace=1.0, smoke=True)[0].row(RowOutcome.SOLVED)
    runs = [pb.run_from_row(cases[0], row)]
    kept, left_out = pb.complete(cases, runs, ["builtin"])
    assert kept == cases[:1] and left_out == [f"{cases[1].domain}/{cases[1].problem}"]
    assert pb.complete(cases, runs, ["builtin", "enhsp"]) == ([], [f"{c.domain}/{c.problem}" for c in cases])


@pytest.mark.parametrize(
    "sets,solved,verdict",
    [
        ({"gen-zenotravel": 30, "gen-driverlog": 18, "gen-rover": 30, "gen-rover-hard": 30}, 100, "met"),
        ({"gen-zenotravel": 30, "gen-driverlog": 18, "gen-rover": 30, "gen-rover-hard": 30}, 99, "NOT met"),
        ({"gen-zenotravel": 30}, 30, "info"),  # a part of the set is reported, not judged
    ],
)
def test_the_generated_target_is_issue_18s_bar_on_the_whole_set(
    sets: dict[str, int], solved: int, verdict: str
) -> None:
    from flexrr.experiment.planner_report import DomainLine, _generated_checks

    lines, left = [], solved
    for name, problems in sets.items():
        mine = min(problems, left)
        left -= mine
        lines.append(DomainLine(name, problems, {"builtin": mine}, {}, {"builtin": mine}, {"builtin": None}))
    first = _generated_checks(lines)[0]
    assert first.verdict.value == verdict
    assert first.line.startswith(f"generated: builtin {solved}/{sum(sets.values())}")
