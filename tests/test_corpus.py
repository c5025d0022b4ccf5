"""Every domain and problem of ../shared/benchmarks parses, checks and grounds."""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import BENCHMARKS, benchmarks
from flexrr.lang.load import load_domain, load_problem
from flexrr.task.ground import ground


def _problems() -> list[tuple[Path, Path]]:
    if not BENCHMARKS.is_dir():
        return []
    pairs = []
    for domain in sorted(BENCHMARKS.glob("*/domain.pddl")) + sorted(
        BENCHMARKS.glob("trajectories/*/domain.pddl")
    ):
        for problem in sorted(domain.parent.glob("p*.pddl")):
            pairs.append((domain, problem))
    return pairs


PAIRS = _problems()


def test_corpus_is_complete() -> None:
    benchmarks()
    domains = {d for d, _ in PAIRS}
    assert len(domains) == 15  # 7 IPC folders + 8 trajectory domains
    assert len(PAIRS) == 7 * 20 + 8 * 12


@pytest.mark.parametrize("domain,problem", PAIRS, ids=[f"{d.parent.name}/{p.stem}" for d, p in PAIRS])
def test_parses_checks_and_grounds(domain: Path, problem: Path) -> None:
    dom = load_domain(domain)
    prob = load_problem(problem, dom)
    task = ground(dom, prob)
    assert task.actions, "a benchmark problem with no reachable action"
    # every atom of the initial state is either static or has an id
    for atom in prob.init_atoms:
        assert atom.predicate in dom.static_predicates() or any(
            name.startswith(f"({atom.predicate}") for name in task.atoms
        )
    # the goal's atoms all have ids (nothing in a benchmark goal is static and false)
    assert not task.goal.blocked
