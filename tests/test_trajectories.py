"""``flexrr validate --trace --json`` reproduces every reference trajectory of ../shared/benchmarks.

The traces were written by numeric-sam's own simulator; we agree with it on
every step of all 96 plans (atoms exactly, fluents within 1e-6).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import BENCHMARKS, benchmarks, run_json
from flexrr.lang.planfile import read_plan_file
from trajectory import read_trajectory


def _cases() -> list[Path]:
    if not BENCHMARKS.is_dir():
        return []
    return sorted(BENCHMARKS.glob("trajectories/*/pfile*.pddl"))


CASES = _cases()


def test_all_trajectories_present() -> None:
    benchmarks()
    assert len(CASES) == 96
    assert len({c.parent.name for c in CASES}) == 8


@pytest.mark.parametrize("problem", CASES, ids=[f"{p.parent.name}/{p.stem}" for p in CASES])
def test_trace_reproduces_trajectory(problem: Path) -> None:
    domain = problem.parent / "domain.pddl"
    solution = problem.with_suffix(".solution")
    code, doc = run_json("validate", str(domain), str(problem), str(solution), "--trace")
    assert code == 0 and doc["status"] == "valid", doc["failure"]
    reference = read_trajectory(problem.with_suffix(".trajectory"))
    trace = doc["trace"]
    assert len(trace) == len(reference) == len(read_plan_file(solution)) + 1
    compared = 0
    for k, (state, (atoms, fluents)) in enumerate(zip(trace, reference, strict=True)):
        assert set(state["atoms"]) == atoms, f"step {k}: atoms differ: {set(state['atoms']) ^ atoms}"
        for name, value in fluents.items():
            ours = state["fluents"].get(name)
            assert ours is not None, f"step {k}: {name} undefined, reference {value}"
            assert abs(ours - value) <= 1e-6, f"step {k}: {name} = {ours}, reference {value}"
            compared += 1
    assert compared > 0
    assert doc["final_state"] == trace[-1]
