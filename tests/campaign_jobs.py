"""Jobs for the campaign tests: sleeps that stand for real work."""

from __future__ import annotations

from flexrr.experiment.cases import Job
from flexrr.experiment.params import SleepParams


def sleep_jobs(
    n: int,
    seconds: float,
    limit_s: float = 60.0,
    prefix: str = "c",
    campaign: str = "test",
    smoke: bool = False,
) -> list[Job]:
    return [
        Job(campaign, smoke, f"{prefix}{i}", "sleep", "none", "", limit_s, params=SleepParams(seconds))
        for i in range(n)
    ]
