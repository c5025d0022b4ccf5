"""The §8.5 bench campaign (experiment/kernel_bench.py): its jobs, and verdicts that can fail."""

from __future__ import annotations

import io
from dataclasses import replace

import pytest

from flexrr.experiment import kernel_bench as kb
from flexrr.experiment.jobs import JOB_FUNCTIONS, run_job
from flexrr.experiment.row import KernelStats, RowOutcome, RunRow


def _row(problem: int, config: str, status: str, cpu: float, variant: str = "hard") -> RunRow:
    job = kb.kernel_bench_jobs(kb.Choice((variant,), (problem,), (0.1,)))[kb.CONFIGS.index(config)]
    stats = KernelStats(0.0, True, problem, 3, status, 50)
    return replace(job.row(RowOutcome.SOLVED), cpu_s=cpu, final_length=50, stats=stats)


def _verdicts(rows: list[RunRow]) -> list[str]:
    out = io.StringIO()
    verdicts = kb.report(kb.cases_of(rows), out)
    assert "k+/scratch" in out.getvalue()
    return verdicts


def test_jobs_are_every_case_in_three_configurations_problem_by_problem() -> None:
    jobs = kb.kernel_bench_jobs(kb.Choice(("hard",), (18, 19), (0.1, 0.5)))
    assert [j.config for j in jobs[:3]] == list(kb.CONFIGS) and len(jobs) == 2 * 2 * 3
    assert [j.size for j in jobs] == [18] * 6 + [19] * 6
    assert len({j.key for j in jobs}) == len(jobs) and "kernel-bench" in JOB_FUNCTIONS
    assert kb.PLUS.race_share > 0 and kb.PLUS.lookahead > 0 and kb.THESIS.race_share == 0


def test_verdicts_pass_when_kernel_plus_is_cheap() -> None:
    rows = [
        _row(18, "kernel", "patched", 4.0),
        _row(18, "kernel+", "patched", 0.2),
        _row(18, "scratch", "replanned", 5.0),
    ]
    rows += [
        _row(20, "kernel", "replanned", 5.1),
        _row(20, "kernel+", "replanned", 5.4),
        _row(20, "scratch", "replanned", 5.0),
    ]
    assert [v.split()[0] for v in _verdicts(rows)] == ["PASS", "PASS"]


def test_verdicts_fail_over_the_price_or_slower_with_a_reachable_kernel() -> None:
    dear = [
        _row(20, "kernel", "replanned", 5.1),
        _row(20, "kernel+", "replanned", 5.6),
        _row(20, "scratch", "replanned", 5.0),
    ]
    verdicts = _verdicts(dear)
    assert verdicts[0].startswith("FAIL") and "p20@0.1" in verdicts[0] and verdicts[1].startswith("PASS")
    slow = [
        _row(18, "kernel", "patched", 4.0),
        _row(18, "kernel+", "replanned", 5.2),
        _row(18, "scratch", "replanned", 5.0),
    ]
    verdicts = _verdicts(slow)
    assert verdicts[0].startswith("PASS") and verdicts[1].startswith("FAIL")


@pytest.mark.slow
def test_one_case_in_three_configurations() -> None:
    # normal p14 at noise 1.0 (the problems shipped with flexrr): every configuration repairs the plan
    jobs = kb.kernel_bench_jobs(kb.Choice(("normal",), (14,), (1.0,)))
    rows = {j.config: run_job(j) for j in jobs}
    assert {c: kb.Case("normal", 14, 1.0, rows).status(c) for c in kb.CONFIGS} == {
        "kernel": "patched",
        "kernel+": "patched",
        "scratch": "replanned",
    }
    assert all((r.final_length or 0) > 0 and r.outcome is RowOutcome.SOLVED for r in rows.values())
    assert [v.split()[0] for v in _verdicts(list(rows.values()))] == ["PASS", "PASS"]
