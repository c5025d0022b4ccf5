"""flexrr inside Unified Planning: UP's own engine test cases, round trips, the §6.7 repairs, bad input."""

from __future__ import annotations

import json
import random
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("unified_planning")

from unified_planning.engines.results import PlanGenerationResultStatus, ValidationResultStatus
from unified_planning.io import PDDLReader
from unified_planning.plans import SequentialPlan
from unified_planning.shortcuts import OneshotPlanner, PlanRepairer, PlanValidator

import flexrr
import flexrr.up
from conftest import BENCHMARKS, run_json
from flexrr import domains
from flexrr.plan.planner import plan
from flexrr.simulate.apply import is_applicable
from flexrr.simulate.predict import predict
from flexrr.supervise.ipc_log import ipc_of
from flexrr.task.ground import ground
from flexrr.task.plan import Step, ipc_plan_text
from flexrr.task.stateio import problem_from_observation, read_observation
from flexrr.task.task import State, Task
from flexrr.up import suite
from flexrr.up.convert import Unsupported, from_up, loaded_to_up, steps_to_up, to_up

# ------------------------------------------------------------------ UP's own engine test cases


@pytest.fixture(scope="module")
def cases() -> list[suite.Case]:
    loaded, _ = suite.load_cases()
    return loaded


@pytest.mark.parametrize(
    "mode,engine", [("oneshot", "flexrr"), ("validation", "flexrr"), ("repair", "flexrr-repair")]
)
def test_up_engine_test_cases(cases: list[suite.Case], mode: str, engine: str) -> None:
    outcomes = suite.run(cases, engine, mode, timeout=5.0)
    errors = [f"{o.case}: {o.status} {o.error}" for o in outcomes if o.error]
    assert not errors, "\n".join(errors)
    supported = [o for o in outcomes if o.supported]
    assert len(supported) >= 20  # UP's numeric and classical cases (the README's table counts them)
    if mode == "validation":
        assert all(o.valid is True for o in supported)  # every verdict is UP's validator's
    else:
        assert all(o.valid is True for o in supported if o.solved)
        assert sum(o.solved for o in supported) >= len(supported) - 1


def test_engines_are_found_by_name_and_routed_by_kind(cases: list[suite.Case]) -> None:
    with OneshotPlanner(name="flexrr") as planner:
        kinds = [planner.supports(c.problem.kind) for c in cases]
    assert any(kinds) and not all(kinds)  # temporal, hierarchical, ... cases are declared unsupported
    with PlanValidator(name="flexrr") as v, PlanRepairer(name="flexrr-repair") as r:
        assert v.name == "flexrr" and r.name == "flexrr-repair"
    assert flexrr.up.register() == ["flexrr", "flexrr-repair"]  # idempotent


def test_the_entry_points_name_the_registered_engines() -> None:
    from importlib.metadata import entry_points

    declared = {e.name: tuple(e.value.split(":")) for e in entry_points(group="unified_planning.engines")}
    assert declared == flexrr.up.ENGINES
    for name, (module, cls) in declared.items():
        assert getattr(__import__(module, fromlist=[cls]), cls)().name == name


# ------------------------------------------------------------------ bad input through UP


def _case(cases: list[suite.Case], name: str) -> suite.Case:
    return next(c for c in cases if c.name == name)


def test_an_unsupported_kind_gets_unsupported_problem_not_an_exception(cases: list[suite.Case]) -> None:
    temporal = _case(cases, "examples:matchcellar").problem
    with OneshotPlanner(name="flexrr") as planner:
        planner.skip_checks = True  # past UP's own kind check: the engine must say it, not crash
        result = planner.solve(temporal, timeout=2)
    assert result.status is PlanGenerationResultStatus.UNSUPPORTED_PROBLEM
    assert result.log_messages and "CONTINUOUS_TIME" in result.log_messages[0].message
    undefined = _case(cases, "examples:basic_undef_numeric")  # its kind says nothing flexrr lacks
    with PlanValidator(name="flexrr") as validator:
        verdict = validator.validate(undefined.problem, undefined.valid_plans[0])
    assert verdict.status is ValidationResultStatus.UNKNOWN
    assert verdict.log_messages and "leaves undefined" in verdict.log_messages[0].message
    with PlanRepairer(name="flexrr-repair") as repairer:
        repairer.skip_checks = True
        assert (
            repairer.repair(temporal, SequentialPlan([])).status
            is PlanGenerationResultStatus.UNSUPPORTED_PROBLEM
        )


def test_a_plan_for_another_problem_is_invalid_and_says_so(cases: list[suite.Case]) -> None:
    robot, blocks = (
        _case(cases, "examples:robot").problem,
        _case(cases, "examples:robot_loader").valid_plans[0],
    )
    with PlanValidator(name="flexrr") as validator:
        verdict = validator.validate(robot, blocks)
    assert verdict.status is ValidationResultStatus.INVALID
    assert verdict.log_messages and "not a plan of this problem" in verdict.log_messages[0].message
    with PlanRepairer(name="flexrr-repair", params={"replan_timeout": 5}) as repairer:
        repaired = repairer.repair(robot, blocks)
    assert repaired.status is PlanGenerationResultStatus.SOLVED_SATISFICING
    assert repaired.metrics and repaired.metrics["repair"] == "replan"


def test_the_validator_names_the_failing_step_and_condition() -> None:
    up_problem, whole, _ = loaded_to_up(flexrr.load("zenotravel", "fig6-7", "fig6-7", state="fig6-8"))
    plan = SequentialPlan(whole.actions[3:])
    with PlanValidator(name="flexrr") as validator:
        verdict = validator.validate(up_problem, plan)
    assert verdict.status is ValidationResultStatus.INVALID
    text = verdict.log_messages[0].message if verdict.log_messages else ""
    assert "partially-valid" in text and "fuel f1" in text, text
    with PlanValidator(name="sequential_plan_validator") as reference:
        assert reference.validate(up_problem, plan).status is ValidationResultStatus.INVALID


# ------------------------------------------------------------------ the §6.7 repairs, given as UP problems

# (domain, problem, events, observed state, step after which it is observed)
THESIS_EXAMPLES = [
    ("rover", "fig6-2", "scenario1", "scenario1", 1),
    ("rover", "fig6-2", "scenario2", "scenario2", 2),
    ("zenotravel", "fig6-7", "fig6-8", "fig6-8", 3),
    ("zenotravel", "fig6-7", "fig6-9", "fig6-9", 3),
]


def _observed_problem(domain: str, problem: str, state: str) -> flexrr.lang.model.Problem:  # type: ignore[name-defined]
    loaded = flexrr.load(domain, problem)
    path = domains.resolve_in(domains.resolve_domain(domain), state, "state")
    return problem_from_observation(loaded.problem, read_observation(path, loaded.domain, loaded.problem))


@pytest.mark.parametrize("domain,problem,events,state,step", THESIS_EXAMPLES)
def test_the_repairer_returns_flexrr_runs_repairs(
    tmp_path: Path, domain: str, problem: str, events: str, state: str, step: int
) -> None:
    log = tmp_path / "run.jsonl"
    run_json("run", domain, problem, problem, "--events", events, "--reserve", "0", "--log", str(log))
    records = [json.loads(line) for line in log.read_text().splitlines()]
    repairs = [r for e in records if e["event"] == "step" for r in e.get("repairs", []) if "plan" in r]
    assert len(repairs) == 1
    expected = repairs[0]
    loaded = flexrr.load(domain, problem, problem)
    assert loaded.plan is not None
    up_problem, fmap = to_up(loaded.domain, _observed_problem(domain, problem, state))
    modality_map = {flat: (action, modality) for flat, action, modality in fmap.entries}
    params = {"modality_map": modality_map, "replan_timeout": 30}
    with PlanRepairer(name="flexrr-repair", params=params) as repairer:
        result = repairer.repair(up_problem, steps_to_up(up_problem, loaded.plan[step:]))
    assert result.status is PlanGenerationResultStatus.SOLVED_SATISFICING
    assert result.metrics is not None and result.metrics["repair"] == expected["kind"]
    got = [f"({a.action.name} {' '.join(str(p) for p in a.actual_parameters)})" for a in result.plan.actions]
    want = ipc_of(loaded.task, expected["plan"]).splitlines()[step:]
    if expected["kind"] == "reconfigure":
        assert got == want  # the same modalities changed, step by step
    else:
        # flexrr run replans in the task grounded from the original problem; the UP problem starts in the
        # observed state, and grounding from it orders the actions otherwise: the same steps (ties broken
        # another way), and exactly flexrr's own replan of the observed problem
        assert sorted(got) == sorted(want), (got, want)
        observed = ground(loaded.domain, _observed_problem(domain, problem, state))
        assert got == ipc_plan_text(plan(observed).plan).splitlines()
    with PlanValidator(name="sequential_plan_validator") as reference:
        assert reference.validate(up_problem, result.plan).status is ValidationResultStatus.VALID


def test_ups_replanner_meta_engine_wraps_flexrr(cases: list[suite.Case]) -> None:
    from unified_planning.shortcuts import Replanner

    robot = _case(cases, "examples:robot").problem
    with Replanner(problem=robot, name="replanner[flexrr]") as replanner:
        result = replanner.resolve(timeout=5)
    assert result.plan is not None and suite._reference_valid(robot, result.plan)


def test_the_modality_groups_are_recovered_without_a_map() -> None:
    loaded = flexrr.load("zenotravel", "fig6-7", "fig6-7")
    up_problem, _ = to_up(loaded.domain, loaded.problem)
    converted = from_up(up_problem, modalities=True)
    assert {a.name: sorted(m.name for m in a.modalities) for a in converted.domain.actions} == {
        a.name: sorted(m.name for m in a.modalities) for a in loaded.domain.actions
    }


# ------------------------------------------------------------------ round trips


def _walk(task: Task, steps: int, seed: int) -> tuple[list[str], State]:
    """A random walk of applicable (action, modality) pairs, by name: the same on equal tasks."""
    rng = random.Random(seed)
    state, names = task.init, []
    by_name = sorted(task.actions, key=lambda a: a.name)
    for _ in range(steps):
        options = [Step(a, m) for a in by_name for m in a.modalities if is_applicable(task, state, a, m)]
        if not options:
            break
        chosen = rng.choice(options)
        names.append(f"{chosen.action.name} @{chosen.modality.name}")
        state = predict(task, (chosen,), state).final_state
    return names, state


def _same_task(a: Task, b: Task) -> None:
    assert sorted((x.name, tuple(m.name for m in x.modalities)) for x in a.actions) == sorted(
        (x.name, tuple(m.name for m in x.modalities)) for x in b.actions
    )
    walk_a, end_a = _walk(a, 12, 7)
    walk_b, end_b = _walk(b, 12, 7)
    assert walk_a == walk_b
    assert a.atom_names(end_a) == b.atom_names(end_b)
    assert a.fluent_values(end_a) == pytest.approx(b.fluent_values(end_b))


@pytest.mark.parametrize("name", domains.shipped())
def test_shipped_domains_round_trip(name: str) -> None:
    for problem in sorted(Path(domains.resolve_domain(name)).parent.glob("*.pddl")):
        if problem.name == "domain.pddl":
            continue
        loaded = flexrr.load(name, problem)
        if any(a.over_all for a in loaded.domain.actions):  # ActS' durative drive (Ch. 9)
            with pytest.raises(Unsupported, match="invariants"):
                to_up(loaded.domain, loaded.problem)
            continue
        up_problem, _ = to_up(loaded.domain, loaded.problem)  # flexrr → UP
        back = from_up(up_problem, modalities=True)  # UP → flexrr, modalities recovered
        _same_task(loaded.task, back.task)
        again = from_up(to_up(back.domain, back.problem)[0], modalities=True)  # → UP → flexrr
        _same_task(back.task, again.task)


def _corpus() -> list[tuple[Path, Path]]:
    if not BENCHMARKS.is_dir():
        return []
    return [
        (d, p) for d in sorted(BENCHMARKS.glob("*/domain.pddl")) for p in sorted(d.parent.glob("p*.pddl"))
    ]


CORPUS = _corpus()
QUICK = [(d, p) for d, p in CORPUS if p.stem in ("p01", "p02")]


def _round_trip(domain: Path, problem: Path) -> None:
    reference = flexrr.load(domain, problem)
    try:
        up_problem = PDDLReader().parse_problem(str(domain), str(problem))
    except Exception:  # UP's reader fails on `total-time` metrics and `either`: start from flexrr's parse
        up_problem, _ = to_up(reference.domain, reference.problem)
    converted = from_up(up_problem)  # UP → flexrr
    _same_task(reference.task, converted.task)
    again = from_up(to_up(converted.domain, converted.problem)[0])  # → UP → flexrr
    _same_task(converted.task, again.task)


@pytest.mark.parametrize("domain,problem", QUICK, ids=[f"{d.parent.name}/{p.stem}" for d, p in QUICK])
def test_benchmarks_round_trip(domain: Path, problem: Path) -> None:
    _round_trip(domain, problem)


@pytest.mark.slow
@pytest.mark.parametrize("domain,problem", CORPUS, ids=[f"{d.parent.name}/{p.stem}" for d, p in CORPUS])
def test_benchmarks_round_trip_all(domain: Path, problem: Path) -> None:
    _round_trip(domain, problem)


def test_the_corpus_is_there_or_skipped_with_a_reason() -> None:
    if not CORPUS:
        pytest.skip("../shared/benchmarks is absent")
    assert len(QUICK) == 14


def test_the_readme_examples_run() -> None:
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Using flexrr from Unified Planning", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 3
    for block in blocks:  # run as a user would paste them
        done = subprocess.run([sys.executable, "-c", block], capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        assert "SequentialPlan" in done.stdout or "INVALID" in done.stdout
