"""A job's params: one frozen dataclass per campaign, JSON (tagged with its kind) only at the worker's pipe."""

from __future__ import annotations

import json
from typing import get_args

import pytest

from flexrr.experiment.acts import acts_jobs
from flexrr.experiment.cases import Job, Selection, jobs_for
from flexrr.experiment.jobs import encode
from flexrr.experiment.params import (
    PARAMS_OF,
    ActsParams,
    CompetenceParams,
    JobParams,
    KernelBenchParams,
    KernelParams,
    PlannerParams,
    ReconScalingParams,
    ScalingParams,
    SleepParams,
    params_from_json,
    params_json,
)

EXAMPLES: tuple[JobParams, ...] = (
    CompetenceParams(
        "fuel:0.1", 1.5, 8.5, hard=True, first_partial=3, bounds=((2, 4.0), (10, 1.25)), reserve=3.0
    ),
    CompetenceParams("fuel:0.1", 0.0, 10.0, suite="tight"),
    ScalingParams("ortools", 3.0, "total-fuel"),
    ScalingParams("highs", 3.0),
    ReconScalingParams(10.0, True),
    KernelParams(14, 1.5, 8.5, 45.0, "/some/where"),
    KernelBenchParams(15),
    PlannerParams("p01.pddl", 10.0, "(define (domain d))", "(define (problem p))"),
    ActsParams(20),
    SleepParams(0.25),
)


def _job(params: JobParams) -> Job:
    return Job("test", True, "c0", "cfg", "rover", "medium", 9.0, 4, 7, 8, 0.1, 12, params=params)


def test_every_kind_is_known_and_distinct() -> None:
    classes = get_args(JobParams)
    assert sorted(c.__name__ for c in PARAMS_OF.values()) == sorted(c.__name__ for c in classes)
    assert {type(p) for p in EXAMPLES} == set(classes)


@pytest.mark.parametrize("params", EXAMPLES, ids=lambda p: type(p).__name__)
def test_a_job_survives_the_workers_pipe(params: JobParams) -> None:
    job = _job(params)
    doc = json.loads(encode(job))
    assert doc["params"]["kind"] == params.kind
    back = Job.from_json(doc)
    assert back == job and type(back.params) is type(params)


def test_the_campaigns_jobs_survive_the_pipe() -> None:
    jobs = [
        *jobs_for("kernel-replanning", Selection(smoke=True, limit=1)),
        *jobs_for("scaling", Selection(domains=("driverlog",), limit=1)),
        *jobs_for("optimise", Selection(domains=("driverlog",), limit=1)),
        *acts_jobs(Selection(smoke=True, limit=1))[:2],
    ]
    assert {type(j.params) for j in jobs} == {KernelParams, ScalingParams, ActsParams}
    assert all(Job.from_json(json.loads(encode(j))) == j for j in jobs)
    optimise = [j.params_as(ScalingParams) for j in jobs if j.campaign == "optimise"]
    assert optimise and all(p.objective for p in optimise)


def test_bounds_are_json_objects_by_goal_index() -> None:
    doc = params_json(CompetenceParams("n", 1.0, 2.0, bounds=((2, 4.0), (10, 1.0))))
    assert doc["bounds"] == {"2": 4.0, "10": 1.0}
    assert params_from_json({**doc, "bounds": {"10": 1, "2": 4.0}}) == CompetenceParams(
        "n", 1.0, 2.0, bounds=((2, 4.0), (10, 1.0))
    )


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"kind": "nope", "seconds": 1.0}, "unknown kind 'nope'"),
        ({"seconds": 1.0}, "unknown kind None"),
        ({"kind": "sleep", "seconds": 1.0, "test_sleep": True}, "unknown key.*test_sleep"),
        ({"kind": "acts"}, "no 'drives'"),
        ({"kind": "acts", "drives": "20"}, "acts.drives: not a int"),
        ({"kind": "acts", "drives": True}, "acts.drives: not a int"),
        ({"kind": "recon-scaling", "timeout": 1.0, "optimise": 1}, "optimise: not a bool"),
        ({"kind": "kernel-bench", "problem": 14, "benchmarks": 3}, r"benchmarks: not a str \| None"),
        (
            {
                "kind": "competence",
                "noise": "n",
                "recon_budget_s": 1,
                "replan_budget_s": 2,
                "bounds": {"x": 1},
            },
            "bounds",
        ),
    ],
)
def test_bad_params_are_refused_by_key(doc: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        params_from_json(doc)


def test_params_as_names_the_job_when_the_kind_is_wrong() -> None:
    job = _job(SleepParams(0.0))
    assert job.params_as(SleepParams) == SleepParams(0.0)
    with pytest.raises(
        TypeError, match="c0 / cfg of campaign 'test': params are SleepParams, not KernelParams"
    ):
        job.params_as(KernelParams)
