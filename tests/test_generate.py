"""Problem generators (App. B): deterministic, well-formed, plans propositionally sound, mostly DMAPs at step 0.

Everything is checked with flexrr's own parser, grounder, predictor and ReCon:
the generators' own arithmetic (which sets the bounds) is never trusted.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Iterable
from functools import cache
from pathlib import Path

import pytest

from conftest import run_cli, run_json
from flexrr import domains
from flexrr.generate import (
    GENERATORS,
    Generated,
    competence_suite,
    extended_suite,
    generate,
    scaling_suite,
    write,
)
from flexrr.lang.load import load_domain, problem_from_text
from flexrr.lang.model import Domain
from flexrr.lang.planfile import parse_plan_text
from flexrr.recon.reconfigure import reconfigure
from flexrr.recon.result import Answer
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, bind_plan
from flexrr.task.task import Task

DOMAINS = sorted(GENERATORS)
SMALL = {"rover": (1, 2, 7, 20), "driverlog": (2, 5, 9), "zenotravel": (1, 4, 9)}


@cache
def shipped(name: str) -> Domain:
    return load_domain(domains.resolve_domain(name))


def bound(case: Generated) -> tuple[Task, Plan]:
    domain = shipped(case.domain)
    task = ground(domain, problem_from_text(case.problem_text, domain, f"{case.name}.pddl"))
    return task, bind_plan(task, parse_plan_text(case.plan_text, f"{case.name}.plan"), f"{case.name}.plan")


def status(case: Generated) -> Status:
    task, plan = bound(case)
    return predict(task, plan).status


def check(cases: Iterable[Generated]) -> collections.Counter[str]:
    """Every case parses, grounds and binds; no plan is invalid; every witness is valid. Count the statuses."""
    counts: collections.Counter[str] = collections.Counter()
    for case in cases:
        task, plan = bound(case)
        assert len(plan) == case.plan_length
        st = predict(task, plan).status
        assert st is not Status.INVALID, case.name
        counts[st.value] += 1
        if case.witness_text is not None:
            witness = bind_plan(task, parse_plan_text(case.witness_text))
            assert [s.action.name for s in witness] == [s.action.name for s in plan]
            assert predict(task, witness).status is Status.VALID, case.name
            counts["witness"] += 1
    return counts


def partially_valid_share(counts: collections.Counter[str]) -> float:
    return counts["partially-valid"] / (counts["partially-valid"] + counts["valid"])


# -- determinism and API ---------------------------------------------------------------


@pytest.mark.parametrize("domain", DOMAINS)
def test_same_seed_same_text(domain: str) -> None:
    for size in SMALL[domain]:
        for hard in (False, True):
            a = generate(domain, size, 3, hard=hard)
            b = generate(domain, size, 3, hard=hard)
            assert a == b
            assert a.size == size and a.seed == 3 and a.hard == hard and a.domain == domain
    assert generate(domain, 9, 0).problem_text != generate(domain, 9, 1).problem_text


@pytest.mark.parametrize("domain", DOMAINS)
def test_hard_keeps_map_and_plan(domain: str) -> None:
    medium, hard = generate(domain, 9, 4), generate(domain, 9, 4, hard=True)
    assert medium.plan_text.splitlines()[1:] == hard.plan_text.splitlines()[1:]
    assert medium.name != hard.name and "hard" in hard.name


def test_frozen_and_unknown_domain() -> None:
    case = generate("rover", 5, 0)
    with pytest.raises(AttributeError):
        case.seed = 1  # type: ignore[misc]
    with pytest.raises(ValueError, match="no generator"):
        generate("blocksworld", 5, 0)
    with pytest.raises(ValueError):
        scaling_suite("zenotravel")
    with pytest.raises(ValueError):
        generate("driverlog", 1, 0)


def test_write(tmp_path: Path) -> None:
    case = generate("driverlog", 6, 2)
    problem_path, plan_path = write(case, tmp_path / "out")
    assert problem_path == tmp_path / "out" / "driverlog-n6-s2.pddl"
    assert problem_path.read_text(encoding="utf-8") == case.problem_text
    assert plan_path.read_text(encoding="utf-8") == case.plan_text
    domain = load_domain(domains.resolve_domain(case.domain))
    assert problem_from_text(problem_path.read_text(), domain).name == case.name


# -- well-formed, sound, and the bounds do what they say ---------------------------------


@pytest.mark.parametrize("domain", DOMAINS)
def test_small_cases_parse_ground_and_are_sound(domain: str) -> None:
    cases = [generate(domain, n, s, hard=h) for n in SMALL[domain] for s in range(3) for h in (False, True)]
    counts = check(cases)
    assert counts["partially-valid"] >= 0.8 * len(cases)


@pytest.mark.parametrize("domain", DOMAINS)
def test_tightness_zero_or_less_gives_valid_plans(domain: str) -> None:
    for size in SMALL[domain]:
        for t in (0.0, -0.3):
            assert status(generate(domain, size, 1, tightness=t)) is Status.VALID


@pytest.mark.parametrize("domain", DOMAINS)
def test_tightness_between_zero_and_one_gives_partially_valid_plans(domain: str) -> None:
    for size in SMALL[domain]:
        case = generate(domain, size, 2, tightness=0.5, hard=True)
        assert status(case) is Status.PARTIALLY_VALID
        check([case])  # and the witness, if known, is valid


def test_rover_tiny_sizes_give_one_to_four_steps() -> None:
    lengths = {generate("rover", n, s).plan_length for n in (1, 2, 3, 4) for s in range(9)}
    assert {1, 2, 3, 4} <= lengths
    one = generate("rover", 1, 0)
    assert one.plan_text.splitlines()[1].startswith("(comm r1 ")


def test_rover_final_comm_and_memory_goal() -> None:
    for seed in range(5):
        case = generate("rover", 12, seed, hard=True)
        steps = [line for line in case.plan_text.splitlines() if line.startswith("(")]
        assert steps[-1].startswith("(comm ")
        assert "(= (memory r1)" in case.problem_text
        assert "(<= (comm_cost)" in case.problem_text and "(<= (infoloss)" in case.problem_text


# -- suites ------------------------------------------------------------------------------


def test_scaling_suites_sizes_and_lengths() -> None:
    rover = scaling_suite("rover")
    assert len(rover) == 405 and len({c.name for c in rover}) == 405
    lengths = [c.plan_length for c in rover]
    assert min(lengths) == 1 and max(lengths) == 50
    per_class = collections.Counter((n - 1) // 10 for n in lengths)  # §7.3: 1-10, ..., 41-50
    assert set(per_class) == {0, 1, 2, 3, 4} and min(per_class.values()) >= 50
    assert collections.Counter(c.size for c in rover) == {n: 9 for n in range(1, 46)}

    driverlog = scaling_suite("driverlog")
    assert len(driverlog) == 225 and len({c.name for c in driverlog}) == 225
    lengths = [c.plan_length for c in driverlog]
    assert min(lengths) <= 10 and 70 <= max(lengths) <= 75
    assert {(n - 1) // 15 for n in lengths} == {0, 1, 2, 3, 4}  # §7.3: 1-15, ..., 61-75


def test_competence_suites_counts() -> None:
    assert len(competence_suite("zenotravel")) == 81
    assert len(competence_suite("driverlog")) == 60
    rover = competence_suite("rover")
    assert len(rover) == 81 and sum(c.hard for c in rover) == 36
    assert all(15 <= c.plan_length <= 20 for c in rover)


@pytest.mark.parametrize("domain", ["rover", "driverlog"])
def test_scaling_smoke_sound_and_mostly_partially_valid(domain: str) -> None:
    cases = scaling_suite(domain, smoke=True)
    assert 15 <= len(cases) <= 25
    assert max(c.plan_length for c in cases) >= 45
    counts = check(cases)
    assert partially_valid_share(counts) >= 0.8


@pytest.mark.parametrize(
    "suite",
    [
        pytest.param(lambda: scaling_suite("rover", smoke=True), id="rover-scaling"),
        pytest.param(lambda: scaling_suite("driverlog", smoke=True), id="driverlog-scaling"),
        pytest.param(lambda: competence_suite("zenotravel", smoke=True), id="zenotravel"),
        pytest.param(lambda: [c for c in competence_suite("rover") if c.hard], id="rover-hard"),
    ],
)
def test_recon_search_answers_on_smoke(
    suite: Callable[[], list[Generated]], capsys: pytest.CaptureFixture[str]
) -> None:
    """ReCon (search) answers every DMAP at step 0; a case with a witness is always reconfigurable."""
    mix: collections.Counter[str] = collections.Counter()
    for case in suite():
        task, plan = bound(case)
        if predict(task, plan).status is not Status.PARTIALLY_VALID:
            mix["not a DMAP"] += 1
            continue
        result = reconfigure(task, plan, 0, task.init, backend="search", timeout_s=10)
        assert result.status in (Answer.RECONFIGURED, Answer.INFEASIBLE), (case.name, result.detail)
        if case.witness_text is not None:
            assert result.status is Answer.RECONFIGURED, case.name
        mix[result.status.value] += 1
    with capsys.disabled():
        print(f"\n  reconfigure mix: {dict(mix)}")
    assert mix["reconfigured"] >= 0.6 * sum(mix.values())


# -- the full suites (slow) --------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("domain", ["rover", "driverlog"])
def test_scaling_suite_full(domain: str) -> None:
    counts = check(scaling_suite(domain))
    assert counts["invalid"] == 0
    assert partially_valid_share(counts) >= 0.9


@pytest.mark.slow
@pytest.mark.parametrize("domain", DOMAINS)
def test_competence_suite_full(domain: str) -> None:
    counts = check(competence_suite(domain))
    assert partially_valid_share(counts) >= 0.9


@pytest.mark.slow
@pytest.mark.parametrize("domain", DOMAINS)
def test_extended_suite(domain: str) -> None:
    cases = extended_suite(domain)
    lengths = sorted(c.plan_length for c in cases)
    assert len(cases) == 9 and lengths[0] >= 80 and 180 <= lengths[-1] <= 240
    counts = check(cases)
    assert partially_valid_share(counts) >= 0.8


@pytest.mark.slow
@pytest.mark.parametrize("domain", ["rover", "driverlog"])
def test_recon_search_on_scaling_suite(domain: str) -> None:
    """The whole §7.3 suite: ReCon answers nearly every case within 10 s; witnesses are never refuted."""
    mix: collections.Counter[str] = collections.Counter()
    for case in scaling_suite(domain):
        task, plan = bound(case)
        if predict(task, plan).status is not Status.PARTIALLY_VALID:
            continue
        result = reconfigure(task, plan, 0, task.init, backend="search", timeout_s=10)
        if case.witness_text is not None:
            assert result.status is not Answer.INFEASIBLE, case.name
        mix[result.status.value] += 1
    total = sum(mix.values())
    assert mix["reconfigured"] + mix["infeasible"] >= 0.97 * total
    assert 0 < mix["infeasible"] < 0.3 * total


# ---------------------------------------------------------------- flexrr generate


def test_generate_command_writes_the_generators_text_and_a_valid_witness(tmp_path: Path) -> None:

    code, doc = run_json(
        "generate", "zenotravel", "--size", "5", "--seed", "1", "-o", str(tmp_path), "--witness"
    )
    case = generate("zenotravel", 5, 1)
    assert code == 0 and doc["name"] == case.name and doc["plan_length"] == case.plan_length
    assert Path(doc["problem"]).read_text(encoding="utf-8") == case.problem_text
    assert Path(doc["plan"]).read_text(encoding="utf-8") == case.plan_text
    # the witness meets every goal from the initial state: validate exits 0 on it
    code, out, _ = run_cli("validate", "zenotravel", doc["problem"], doc["witness"])
    assert code == 0, out


def test_generate_command_rejects_bad_usage(tmp_path: Path) -> None:

    assert run_cli("generate", "rover", "--size", "0", "-o", str(tmp_path))[0] == 2
    assert run_cli("generate", "nosuch", "--size", "3")[0] == 2
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    code, _, err = run_cli("generate", "rover", "--size", "3", "-o", str(blocker / "sub"))
    assert code == 2 and "cannot write" in err and "Traceback" not in err


def test_a_plan_without_a_better_witness_is_its_own() -> None:
    """Generated driverlog size 3 seed 27: no other modality of its drives is quicker or more frugal (it drew forever)."""
    from flexrr.generate import generate as draw

    assert draw("driverlog", 3, 27) is not None
