"""The built-in planner: valid plans everywhere, replanning from observed states, and BFS-exact unsolvability."""

from __future__ import annotations

import math
import random
import sys
import textwrap
import time
from collections import deque
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import BENCHMARKS, run_cli, run_json
from flexrr import domains
from flexrr.lang.load import domain_from_text, load_domain, load_problem, problem_from_text
from flexrr.plan import planner
from flexrr.plan.external import CommandPlanner, EnhspPlanner, enhsp_available
from flexrr.plan.heuristic import PlanningGoal, planning_goal
from flexrr.plan.planner import PlanStatus, plan, relaxed_task
from flexrr.plan.relaxed import RelaxedTask
from flexrr.plan.search import is_goal
from flexrr.plan.step import applicable, successor
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.task import Task


def _shipped(name: str, problem: str) -> Task:
    path = domains.resolve_domain(name)
    domain = load_domain(path)
    return ground(domain, load_problem(domains.resolve_in(path, problem, "problem"), domain))


@pytest.mark.parametrize(
    "name,problem", [("rover", "fig6-2"), ("zenotravel", "fig6-7"), ("driverlog", "example")]
)
@pytest.mark.parametrize("search", ["gbfs", "wastar", "astar"])
def test_shipped_problems_are_solved_with_valid_plans(name: str, problem: str, search: str) -> None:
    task = _shipped(name, problem)
    result = plan(task, search=search, timeout_s=30)
    assert result.status is PlanStatus.SOLVED
    assert predict(task, result.plan).status is Status.VALID


IPC_FOLDERS = ("zenotravel-numeric", "driverlog-numeric", "rovers-numeric", "driverlog-hard-numeric")
IPC = [
    pytest.param(d, f"p{k:02d}", marks=[pytest.mark.slow] if k > 8 else [], id=f"{d}/p{k:02d}")
    for d in IPC_FOLDERS
    for k in range(1, 21)
]
# solved quickly by the default configuration: a regression set (coverage is measured by bench/planner.py)
MUST_SOLVE = {f"{d}/p{k:02d}" for d in IPC_FOLDERS for k in range(1, 6)}


@pytest.mark.parametrize("folder,problem", IPC)
def test_every_plan_found_on_ipc_problems_is_valid(folder: str, problem: str) -> None:
    if not BENCHMARKS.is_dir():
        pytest.skip("benchmarks not present")
    domain = load_domain(BENCHMARKS / folder / "domain.pddl")
    task = ground(domain, load_problem(BENCHMARKS / folder / f"{problem}.pddl", domain))
    result = plan(task, timeout_s=20)
    if f"{folder}/{problem}" in MUST_SOLVE:
        assert result.status is PlanStatus.SOLVED, result
    if result.status is PlanStatus.SOLVED:
        assert predict(task, result.plan).status is Status.VALID
    else:
        assert result.status is PlanStatus.TIMEOUT  # these problems are all solvable


@pytest.mark.parametrize("state,needs", [("fig6-9", "(refuel f1 a2)"), ("fig6-8", None)])
def test_replanning_from_an_observed_zenotravel_state(state: str, needs: str | None) -> None:
    code, doc = run_json("plan", "zenotravel", "fig6-7", "--state", state)
    assert code == 0 and doc["status"] == "solved" and doc["valid"]
    if needs:
        assert needs in doc["plan"]


def test_replanning_from_rover_scenario_2_adds_a_communication() -> None:
    code, doc = run_json("plan", "rover", "fig6-2", "--state", "scenario2")
    assert code == 0 and doc["valid"]
    steps = doc["plan"].splitlines()
    first_drive = next(i for i, s in enumerate(steps) if s.startswith("(drive"))
    assert any(s.startswith("(comm") for s in steps[:first_drive]), steps  # memory freed before driving on


def test_cli_plan_writes_the_plan_file(tmp_path: Path) -> None:
    out = tmp_path / "p.plan"
    code, _stdout, _ = run_cli("plan", "rover", "fig6-2", "-o", str(out), "--quiet")
    assert code == 0
    code, _, _ = run_cli("validate", "rover", "fig6-2", str(out))
    assert code == 0


def test_an_upper_bound_that_can_only_get_worse_is_a_dead_end() -> None:
    task = _shipped("rover", "fig6-2")
    impossible = task.problem.path
    assert impossible
    # (< (time) 50) with time already 60: nothing decreases time, so the search stops at once
    values = list(task.init.values)
    values[task.fluent_ids["(time)"]] = 60.0
    from flexrr.task.task import State

    result = plan(task, State(task.init.atoms, tuple(values)), timeout_s=30)
    assert result.status is PlanStatus.UNSOLVABLE and result.expanded == 0


# ------------------------------------------------------------------ external planners

FAKE = textwrap.dedent(
    """
    import sys, time
    args = sys.argv[1:]
    if "--sleep" in args:
        time.sleep(60)
    print("; a planner that always answers the same")
    print("0: (BOARD_NORMAL p1 f1 a1)")
    print("1: (board_express p2 f1 a1)")
    print("2: (fly_zoom f1 a1 a2)")
    """
)


def test_command_planner_parses_flattened_plans(tmp_path: Path) -> None:
    script = tmp_path / "fake.py"
    script.write_text(FAKE)
    task = _shipped("zenotravel", "fig6-7")
    planner = CommandPlanner(f"{sys.executable} {script} {{domain}} {{problem}}")
    result = planner.solve(task, task.init, task.goal, 10)
    assert result.status is PlanStatus.SOLVED
    assert [s.text() for s in result.plan] == [
        "(board p1 f1 a1) @normal",
        "(board p2 f1 a1) @express",
        "(fly f1 a1 a2) @zoom",
    ]


def test_command_planner_is_killed_at_the_budget(tmp_path: Path) -> None:
    script = tmp_path / "fake.py"
    script.write_text(FAKE)
    task = _shipped("zenotravel", "fig6-7")
    result = CommandPlanner(f"{sys.executable} {script} --sleep {{domain}} {{problem}}").solve(
        task, task.init, task.goal, 0.5
    )
    assert result.status is PlanStatus.TIMEOUT


def test_command_template_needs_domain_and_problem() -> None:
    with pytest.raises(ValueError):
        CommandPlanner("planner --only-domain {domain}")


needs_enhsp = pytest.mark.skipif(enhsp_available() is not None, reason=str(enhsp_available()))


@needs_enhsp
def test_enhsp_gives_valid_mma_plans() -> None:
    task = _shipped("zenotravel", "fig6-7")
    result = EnhspPlanner().solve(task, task.init, task.goal, 60)
    assert result.status is PlanStatus.SOLVED
    assert predict(task, result.plan).status is Status.VALID
    assert any(s.modality.name in ("cruise", "zoom") for s in result.plan)


@needs_enhsp
def test_enhsp_keeps_its_budget_jvm_start_included() -> None:
    task = _shipped("zenotravel", "fig6-7")
    t0 = time.perf_counter()
    result = EnhspPlanner(params="-planner sat-hmrph").solve(task, task.init, task.goal, 0.05)
    assert result.status is PlanStatus.TIMEOUT
    assert time.perf_counter() - t0 < 0.05 + 0.5


SAME_NAME = """
(define (domain same-name) (:requirements :typing :fluents)
 (:predicates (stock) (done))
 (:functions (stock))
 (:action make :parameters () :precondition (and (stock) (>= (stock) 1))
  :effect (and (done) (decrease (stock) 1))))
"""


@needs_enhsp
@pytest.mark.parametrize(("amount", "status"), [(2, PlanStatus.SOLVED), (0, PlanStatus.UNSOLVABLE)])
def test_enhsp_reads_a_predicate_and_a_function_of_one_name(amount: int, status: PlanStatus) -> None:
    """Unified Planning's reader refuses such a domain; ENHSP's jar, run directly, does not."""
    domain = domain_from_text(SAME_NAME, "same.pddl")
    problem = f"(define (problem p) (:domain same-name) (:init (stock) (= (stock) {amount})) (:goal (done)))"
    task = ground(domain, problem_from_text(problem, domain, "p.pddl"))
    result = EnhspPlanner().solve(task, task.init, task.goal, 30)
    assert result.status is status, result.detail
    if status is PlanStatus.SOLVED:
        assert predict(task, result.plan).status is Status.VALID
    else:
        assert "unsolvable" in result.detail


# ------------------------------------------------------------------ exactness on finite tasks

FUEL_DOMAIN = """
(define (domain fuel-graph)
 (:requirements :typing :fluents)
 (:types node)
 (:predicates (at ?n - node) (edge ?a ?b - node) (station ?n - node) (visited ?n - node))
 (:functions (fuel) (cap) (cost ?a ?b - node))
 (:action move
  :parameters (?a ?b - node)
  :precondition (and (at ?a) (edge ?a ?b))
  :effect (and (at ?b) (not (at ?a)) (visited ?b))
  :modalities ((eco :precondition (>= (fuel) (cost ?a ?b)) :effect (decrease (fuel) (cost ?a ?b)))
               (fast :precondition (>= (fuel) (* 2 (cost ?a ?b))) :effect (decrease (fuel) (* 2 (cost ?a ?b))))))
 (:action refuel
  :parameters (?n - node)
  :precondition (and (at ?n) (station ?n) (< (fuel) (cap)))
  :effect (assign (fuel) (cap))))
"""


def _fuel_problem(seed: int) -> str:
    rng = random.Random(seed)
    n = rng.randint(3, 6)
    nodes = [f"n{k}" for k in range(n)]
    init = ["(at n0)", f"(= (fuel) {rng.randint(0, 4)})", f"(= (cap) {rng.randint(1, 5)})"]
    for a in nodes:
        for b in nodes:
            if a != b and rng.random() < 0.35:
                init += [f"(edge {a} {b})", f"(= (cost {a} {b}) {rng.randint(1, 3)})"]
    init += [f"(station {a})" for a in nodes if rng.random() < 0.3]
    goal = [f"(visited {nodes[-1]})"]
    if rng.random() < 0.5:
        goal.append(f"(>= (fuel) {rng.randint(0, 3)})")
    return (
        f"(define (problem fg-{seed}) (:domain fuel-graph) (:objects {' '.join(nodes)} - node) "
        f"(:init {' '.join(init)}) (:goal (and {' '.join(goal)})))"
    )


def _bfs_solvable(task: Task, fluent: str | None = None, bound: float = math.inf) -> bool:
    """Breadth-first search; with ``fluent``, states past ``bound`` on it are pruned (time only grows, so
    they cannot reach the goal)."""
    relaxed = relaxed_task(task)
    goal = planning_goal(relaxed, task.goal)
    f = None if fluent is None else task.fluent_ids[fluent]
    seen = {task.init}
    queue = deque([task.init])
    while queue:
        state = queue.popleft()
        if is_goal(goal, state, task.tolerance):
            return True
        for op in applicable(relaxed, state):
            child = successor(state, op)
            if (f is None or child.values[f] <= bound + 1e-9) and child not in seen:
                seen.add(child)
                queue.append(child)
    return False


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**7))
def test_unsolvable_exactly_when_breadth_first_search_finds_no_plan(seed: int) -> None:
    domain = domain_from_text(FUEL_DOMAIN, "fuel.pddl")
    task = ground(domain, problem_from_text(_fuel_problem(seed), domain, "fuel-problem.pddl"))
    solvable = _bfs_solvable(task)
    for search in ("gbfs", "wastar"):
        result = plan(task, search=search, timeout_s=30)
        if solvable:
            assert result.status is PlanStatus.SOLVED, (seed, search)
            assert predict(task, result.plan).status is Status.VALID
        else:
            assert result.status is PlanStatus.UNSOLVABLE, (seed, search)


BUDGET_DOMAIN = (
    FUEL_DOMAIN.replace(
        "(:functions (fuel) (cap) (cost ?a ?b - node))",
        "(:functions (fuel) (cap) (cost ?a ?b - node) (time))",
    )
    .replace(
        ":effect (decrease (fuel) (cost ?a ?b)))",
        ":effect (and (decrease (fuel) (cost ?a ?b)) (increase (time) (* 2 (cost ?a ?b)))))",
    )
    .replace(
        ":effect (decrease (fuel) (* 2 (cost ?a ?b)))))",
        ":effect (and (decrease (fuel) (* 2 (cost ?a ?b))) (increase (time) (cost ?a ?b)))))",
    )
    .replace(":effect (assign (fuel) (cap))))", ":effect (and (assign (fuel) (cap)) (increase (time) 1))))")
)


def _budget_problem(seed: int) -> str:
    rng = random.Random(seed)
    text = _fuel_problem(seed).replace("(:init ", "(:init (= (time) 0) ")
    bound = rng.randint(0, 12)
    return text.replace("(:goal (and ", f"(:goal (and (<= (time) {bound}) ")


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**7))
def test_with_a_budget_unsolvable_exactly_when_breadth_first_search_finds_no_plan(seed: int) -> None:
    # the goal's (<= (time) B) is a budget: plan-then-allocate runs, and the complete search decides the rest
    domain = domain_from_text(BUDGET_DOMAIN, "budget.pddl")
    text = _budget_problem(seed)
    task = ground(domain, problem_from_text(text, domain, "budget-problem.pddl"))
    bound = float(text.split("(<= (time) ")[1].split(")")[0])
    solvable = _bfs_solvable(task, "(time)", bound)
    for probe in (planner.PROBE_S, 0.0):  # 0: no first complete search, plan-then-allocate runs first
        saved, planner.PROBE_S = planner.PROBE_S, probe
        try:
            result = plan(task, timeout_s=30)
        finally:
            planner.PROBE_S = saved
        if solvable:
            assert result.status is PlanStatus.SOLVED, (seed, probe)
            assert predict(task, result.plan).status is Status.VALID
        else:
            assert result.status is PlanStatus.UNSOLVABLE, (seed, probe)


def test_the_node_budget_bounds_every_phase_together() -> None:
    from flexrr.generate import generate

    case = generate("zenotravel", 8, 0)  # budgets in the goal: the three phases run
    domain = load_domain(domains.resolve_domain(case.domain))
    task = ground(domain, problem_from_text(case.problem_text, domain, "gen.pddl"))
    result = plan(task, timeout_s=60, max_nodes=150)
    assert result.expanded <= 150
    assert result.status is not PlanStatus.UNSOLVABLE
    if result.status is PlanStatus.SOLVED:
        assert predict(task, result.plan).status is Status.VALID


def test_skeleton_weights_move_toward_the_overspent_budget() -> None:
    from flexrr.plan.allocate import _reweighted

    # a skeleton spent 1.4 of the time budget and 0.6 of the fuel budget: time gets dearer, fuel cheaper
    time_w, fuel_w = _reweighted(None, [1.4, 0.6])
    assert time_w > 1.0 > fuel_w
    assert time_w == pytest.approx(1.4) and fuel_w == pytest.approx(0.6)
    # the factors stay within [1/2, 2] and compose with the weights already in use
    assert _reweighted([1.5, 1.0], [10.0, 0.0]) == pytest.approx([3.0, 0.5])
    assert _reweighted([1.0, 1.0], [0.0, 0.0]) == [1.0, 1.0]


def _generated(domain_name: str, size: int, seed: int, hard: bool = False) -> Task:
    from flexrr.generate import generate

    case = generate(domain_name, size, seed, hard=hard)
    domain = load_domain(domains.resolve_domain(case.domain))
    return ground(domain, problem_from_text(case.problem_text, domain, "gen.pddl"))


def test_perturbed_skeleton_costs_keep_achiever_groups_equal_and_repeat() -> None:
    from flexrr.plan.allocate import NOISE_HIGH, NOISE_LOW, _noise
    from flexrr.plan.costs import budgets, operator_costs

    task = _generated("zenotravel", 8, 0)
    relaxed = relaxed_task(task)
    spend = budgets(relaxed, planning_goal(relaxed, task.goal), task.init.values)
    costs = operator_costs(relaxed, spend, task.init.values)
    noisy = _noise(relaxed, costs, 3)
    assert noisy == _noise(relaxed, costs, 3) and noisy != _noise(relaxed, costs, 4)
    by_group: dict[int, set[float]] = {}
    for op in relaxed.operators:
        factor = noisy[op.index] / costs[op.index]
        assert NOISE_LOW - 1e-9 <= factor <= NOISE_HIGH + 1e-9
        by_group.setdefault(relaxed.group_of[op.index], set()).add(round(noisy[op.index], 12))
    assert all(len(v) == 1 for v in by_group.values())  # the relaxation's achiever groups need equal costs


def test_later_skeleton_rounds_rerun_only_fresh_configurations_closest_first() -> None:
    from flexrr.deadline import Deadline
    from flexrr.plan.allocate import AGENTS, CONFIGS, RERUN_MIN_S, SERIAL, Budgeted, _Allocator
    from flexrr.plan.costs import budgets

    task = _generated("zenotravel", 8, 0)
    relaxed = relaxed_task(task)
    target = planning_goal(relaxed, task.goal)
    spend = budgets(relaxed, target, task.init.values)
    run = _Allocator(
        Budgeted(task, relaxed, task.init, task.goal, target, spend), Deadline.after(5), None, None
    )
    agents = [c for c in CONFIGS if c[0] in AGENTS]
    assert [name for name, _ in agents] == ["agf", "agw"]
    assert run.decomposition is not None  # the aircraft are agents
    assert run.schedule(CONFIGS) == agents  # the agents' configurations alone first
    run.ran, run.took = {"agf", "agw"}, {"agf": 0.1}
    assert run.schedule(CONFIGS) == agents  # one found a skeleton: alone again, for half the time
    run.took = {}
    plain = [c for c in CONFIGS if c[0] not in AGENTS]
    others = [c for c in plain if c[0] not in SERIAL]
    serial = [c for c in plain if c[0] in SERIAL]
    assert [name for name, _ in serial] == ["ser", "ser2"]
    assert run.schedule(CONFIGS) == serial  # none found one: then the serial configurations alone
    run.ran = {"ser", "ser2"}
    run.agents_until = 0.0  # the agents' share of the time is over
    assert run.schedule(plain) == others  # then every configuration not tried yet, with the plain costs
    run.ran = {name for name, _ in plain}
    assert run.schedule(plain) == plain  # no configuration has found a skeleton yet: all of them again
    run.took = {"ff2": 0.1, "wa2": 0.5, "wa5": 0.2}
    run.stale = {"wa5"}  # it found a skeleton another configuration had found
    run.closest = {"ff2": 1.08, "wa2": 1.05}
    assert [name for name, _ in run.schedule(plain)] == ["wa2", "ff2"]
    assert run.allowed("ff2", 9.0) == pytest.approx(max(RERUN_MIN_S, 0.4))
    assert run.allowed("gc", 9.0) == 9.0
    run.stale = {"ff2", "wa2", "wa5"}  # every one stale: they all run again rather than none
    assert {name for name, _ in run.schedule(plain)} == {"ff2", "wa2", "wa5"}


HOP = """
(define (domain hop)
  (:requirements :typing :fluents :multi-modality)
  (:types place)
  (:predicates (at ?p - place) (link ?a ?b - place))
  (:functions (time) (fuel))
  (:action hop :parameters (?a ?b - place) :precondition (and (at ?a) (link ?a ?b))
    :effect (and (not (at ?a)) (at ?b))
    :modalities ((fast :effect (and (increase (time) 1) (increase (fuel) 3)))
                 (slow :effect (and (increase (time) 3) (increase (fuel) 1))))))
"""


def _hops(n: int, time_bound: int, fuel_bound: int) -> Task:
    places = " ".join(f"q{i}" for i in range(n + 1))
    links = " ".join(f"(link q{i} q{i + 1})" for i in range(n))
    goal = f"(at q{n}) (<= (time) {time_bound}) (<= (fuel) {fuel_bound})"
    problem = (
        f"(define (problem p) (:domain hop) (:objects {places} - place)"
        f" (:init (at q0) {links} (= (time) 0) (= (fuel) 0)) (:goal (and {goal})))"
    )
    return _text_task(HOP, problem)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 5), time_bound=st.integers(0, 16), fuel_bound=st.integers(0, 16))
def test_a_skeleton_is_overspent_only_when_no_modalities_keep_within_the_budgets(
    n: int, time_bound: int, fuel_bound: int
) -> None:
    from flexrr.deadline import Deadline
    from flexrr.plan.allocate import allocate, overspent
    from flexrr.plan.costs import budgets
    from flexrr.task.plan import Step

    task = _hops(n, time_bound, fuel_bound)
    relaxed = relaxed_task(task)
    spend = budgets(relaxed, planning_goal(relaxed, task.goal), task.init.values)
    assert len(spend.forms) == 2
    ops = [next(op for op in relaxed.operators if op.action.name == f"(hop q{i} q{i + 1})") for i in range(n)]
    # k fast hops and n - k slow ones: time 3n - 2k, fuel n + 2k
    feasible = any(3 * n - 2 * k <= time_bound and n + 2 * k <= fuel_bound for k in range(n + 1))
    if overspent(relaxed, spend, ops, task.tolerance):
        assert not feasible
        steps = tuple(Step(op.action, op.modality) for op in ops)
        assert allocate(task, task.goal, task.init, steps, Deadline.after(10)) is None


def test_the_mix_of_two_budgets_proves_an_overspending_neither_budget_alone_does() -> None:
    from flexrr.plan.allocate import overspent
    from flexrr.plan.costs import budgets

    task = _hops(4, 7, 7)
    relaxed = relaxed_task(task)
    spend = budgets(relaxed, planning_goal(relaxed, task.goal), task.init.values)
    ops = [next(op for op in relaxed.operators if op.action.name == f"(hop q{i} q{i + 1})") for i in range(4)]
    # 4 hops: all fast keeps within the time, all slow within the fuel, but 12 - 2k <= 7 and 4 + 2k <= 7
    # have no k in common
    assert overspent(relaxed, spend, ops, task.tolerance)
    assert not overspent(relaxed, spend, ops[:3], task.tolerance)  # 3 hops: 2 fast, 1 slow fit


def test_only_a_skeleton_closer_to_the_budgets_than_those_thinned_before_is_thinned(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from flexrr.deadline import Deadline
    from flexrr.plan import allocate
    from flexrr.plan.costs import budgets
    from flexrr.plan.search import SearchResult, SearchStatus

    task = _hops(4, 7, 7)  # no modalities allocate: every skeleton is thinned or not
    relaxed = relaxed_task(task)
    target = planning_goal(relaxed, task.goal)
    spend = budgets(relaxed, target, task.init.values)
    run = allocate._Allocator(
        allocate.Budgeted(task, relaxed, task.init, task.goal, target, spend), Deadline.after(10), None, None
    )
    thinned: list[int] = []
    monkeypatch.setattr(allocate, "thin", lambda *args: thinned.append(len(thinned)))

    def hops(*modalities: str) -> SearchResult:
        ops = tuple(
            next(
                op
                for op in relaxed.operators
                if op.action.name == f"(hop q{i} q{i + 1})" and op.modality.name == name
            )
            for i, name in enumerate(modalities)
        )
        return SearchResult(SearchStatus.SOLVED, ops, 0, 0, 0, 0.0, 0.0)

    costs = [1.0] * len(relaxed.operators)
    for modalities in [("fast",) * 4, ("fast", "fast", "slow", "slow"), ("slow",) * 4, ("fast", "slow") * 2]:
        assert run.allocated(hops(*modalities), "test/0", costs) is None
    # 12/7 of the fuel, then 8/7 of both (thinned); 12/7 of the time, 8/7 again (not thinned)
    assert thinned == [0, 1]


def test_a_generated_rover_case_without_a_reconfiguration_is_proved_unsolvable() -> None:
    """rover n5 s0: the rover generator has no witness, and here none exists; the answer is a proof.

    Both pictures take 1 time unit, the only road s5-s2 (5 units) takes 2.5 at the agile speed, and
    the final comm sends at least 2 units of data at bandwidth 2: 5.5 > 5.03, the time budget.
    """
    task = _generated("rover", 5, 0)
    assert not _bfs_solvable(task, "(time)", 5.03)
    assert plan(task, timeout_s=30).status is PlanStatus.UNSOLVABLE


# ------------------------------------------------------------------ state-dependent effects, undefined fluents

SAILING = """
(define (domain boat)
  (:functions (x) (v))
  (:predicates (done))
  (:action east :parameters () :precondition (and) :effect (increase (x) (* (v) 2)))
  (:action west :parameters () :precondition (and) :effect (decrease (x) (* (v) 2)))
  (:action faster :parameters () :precondition (<= (v) 2) :effect (increase (v) 1))
  (:action slower :parameters () :precondition (>= (v) 1) :effect (decrease (v) 1))
  (:action finish :parameters () :precondition (and (>= (x) 600) (<= (x) 606) (<= (v) 1)) :effect (done)))
"""
BUILD = """
(define (domain build)
  (:types cart)
  (:predicates (potential ?c - cart) (built ?c - cart))
  (:functions (load ?c - cart))
  (:action build :parameters (?c - cart) :precondition (potential ?c)
    :effect (and (built ?c) (not (potential ?c)) (assign (load ?c) 0)))
  (:action fill :parameters (?c - cart) :precondition (and (built ?c) (<= (load ?c) 4))
    :effect (increase (load ?c) 1)))
"""


def _text_task(domain_text: str, problem_text: str) -> Task:
    domain = domain_from_text(domain_text, "domain.pddl")
    return ground(domain, problem_from_text(problem_text, domain, "problem.pddl"))


def test_effects_that_depend_on_fluents_are_planned_for() -> None:
    # the heuristic must not count moving west (it lowers x here) as a way of raising x: it once did,
    # and the search wandered
    task = _text_task(
        SAILING, "(define (problem p) (:domain boat) (:init (= (x) 0) (= (v) 1)) (:goal (done)))"
    )
    result = plan(task, timeout_s=10)
    assert result.status is PlanStatus.SOLVED
    assert predict(task, result.plan).status is Status.VALID
    assert len(result.plan) <= 320


def test_a_condition_on_a_fluent_undefined_now_is_no_dead_end() -> None:
    # (load c1) is undefined until build assigns it: the relaxation must not call the goal unreachable
    task = _text_task(
        BUILD,
        "(define (problem p) (:domain build) (:objects c1 - cart) (:init (potential c1))"
        " (:goal (>= (load c1) 3)))",
    )
    result = plan(task, timeout_s=30)
    assert result.status is PlanStatus.SOLVED
    assert str(result.plan[0].action.name) == "(build c1)"
    assert predict(task, result.plan).status is Status.VALID


WATER = """
(define (domain water)
  (:functions (x) (carry) (poured) (loaded))
  (:action right :parameters () :precondition (<= (x) 9) :effect (increase (x) 1))
  (:action left :parameters () :precondition (>= (x) 1) :effect (decrease (x) 1))
  (:action load :parameters () :precondition (and (= (x) 0) (<= (carry) 1))
    :effect (and (increase (carry) 1) (increase (loaded) 1)))
  (:action pour :parameters () :precondition (and (= (x) 8) (>= (carry) 1))
    :effect (and (decrease (carry) 1) (increase (poured) 1))))
"""


def _water_task() -> tuple[Task, RelaxedTask, PlanningGoal]:
    """Six units to pour at x = 8, two carried at most from the tap at x = 0: its task, relaxation and goal."""
    task = _text_task(
        WATER,
        "(define (problem p) (:domain water) (:init (= (x) 3) (= (carry) 0) (= (poured) 0) (= (loaded) 0))"
        " (:goal (and (= (poured) 6) (= (loaded) (poured)))))",
    )
    relaxed = relaxed_task(task)
    return task, relaxed, planning_goal(relaxed, task.goal)


def test_the_repeating_lookahead_walks_tasks_without_atoms() -> None:
    from flexrr.plan.heuristic import NumericRelaxation
    from flexrr.plan.search import SearchOptions, SearchStatus, best_first

    task, relaxed, goal = _water_task()
    expanded = {}
    for name, options in {
        "none": SearchOptions(),
        "by atoms": SearchOptions(lookahead=True),
        "repeating": SearchOptions(lookahead=True, repeat_lookahead=True),
    }.items():
        result = best_first(
            relaxed, task.init, goal, NumericRelaxation(relaxed, goal, consumption=True), options
        )
        assert result.status is SearchStatus.SOLVED
        steps = tuple(planner.Step(op.action, op.modality) for op in result.operators)
        assert predict(task, steps).status is Status.VALID
        expanded[name] = result.expanded
    # the atoms never change, so a walk that stops on repeated atoms stops at once
    assert expanded["by atoms"] == expanded["none"]
    assert expanded["repeating"] < expanded["none"]


def test_the_numeric_walk_carries_loads_in_trips_to_the_goal() -> None:
    # two units at most are carried: six pours need three trips between the tap (x = 0) and the plant (x = 8),
    # which the walk takes from the first state (load twice, go, pour twice, come back for more)
    from flexrr.deadline import Deadline
    from flexrr.plan.heuristic import NumericRelaxation
    from flexrr.plan.lookahead import walk
    from flexrr.plan.search import SearchOptions, SearchStatus, best_first

    task, relaxed, goal = _water_task()
    first = NumericRelaxation(relaxed, goal, consumption=True)(task.init)
    steps, far = walk(
        relaxed, task.init, goal, first.plan, first.repetitions, task.tolerance, Deadline.none()
    )
    assert is_goal(goal, far, task.tolerance)
    walked = tuple(planner.Step(op.action, op.modality) for op in steps)
    assert predict(task, walked).status is Status.VALID
    assert [op.action.name for op in steps].count("(load)") == 6
    result = best_first(
        relaxed,
        task.init,
        goal,
        NumericRelaxation(relaxed, goal, consumption=True),
        SearchOptions(walk=True),
    )
    assert result.status is SearchStatus.SOLVED
    assert result.expanded == 1


def test_the_portfolio_runs_its_configurations_in_turn() -> None:
    task, relaxed, goal = _water_task()
    from flexrr.deadline import Deadline

    complete = planner._Complete(relaxed, goal, [], None, Deadline.none())

    one = complete.search(task.init, Deadline.none(), 5, (planner.PLAIN,))
    two = complete.search(task.init, Deadline.none(), 5, (planner.PLAIN, planner.PORTFOLIO[-1]))
    assert one.status is two.status is planner.SearchStatus.TIMEOUT  # the node budget is shared
    assert two.expanded <= 5
    whole = complete.search(task.init, Deadline.none(), None, planner.PORTFOLIO)
    assert whole.status is planner.SearchStatus.SOLVED


LINE = """
(define (domain line)
  (:types place package)
  (:predicates (next ?a ?b - place) (truck ?p - place) (at ?k - package ?p - place) (carried ?k - package))
  (:functions (time))
  (:action drive :parameters (?a ?b - place) :precondition (and (truck ?a) (next ?a ?b))
    :effect (and (not (truck ?a)) (truck ?b) (increase (time) 1)))
  (:action load :parameters (?k - package ?p - place) :precondition (and (truck ?p) (at ?k ?p))
    :effect (and (not (at ?k ?p)) (carried ?k) (increase (time) 1)))
  (:action unload :parameters (?k - package ?p - place) :precondition (and (truck ?p) (carried ?k))
    :effect (and (not (carried ?k)) (at ?k ?p) (increase (time) 1))))
"""


def _line_task() -> Task:
    """A truck at l0 on the line l0 - l5; far goes from l4 to l5, near from l1 to l0 (with a time budget)."""
    places = " ".join(f"l{i}" for i in range(6))
    links = " ".join(f"(next l{i} l{i + 1}) (next l{i + 1} l{i})" for i in range(5))
    return _text_task(
        LINE,
        f"(define (problem p) (:domain line) (:objects {places} - place far near - package)"
        f" (:init (truck l0) (at far l4) (at near l1) {links} (= (time) 0))"
        " (:goal (and (at far l5) (at near l0) (<= (time) 40))))",
    )


def test_the_serialised_skeleton_reaches_the_nearest_goal_atom_first() -> None:
    from dataclasses import replace

    from flexrr.deadline import Deadline
    from flexrr.plan.heuristic import NumericRelaxation
    from flexrr.plan.search import SearchOptions, SearchStatus
    from flexrr.plan.serialise import nearest_atoms, serialised

    task = _line_task()
    relaxed = relaxed_task(task)
    goal = planning_goal(relaxed, replace(task.goal, numeric=()))  # the skeleton goal: no budget
    heuristic = NumericRelaxation(relaxed, goal)
    near, far = task.atom_ids["(at near l0)"], task.atom_ids["(at far l5)"]
    assert nearest_atoms(heuristic, task.init) == (near,)
    assert nearest_atoms(heuristic, task.init, 2) == (near, far)
    result = serialised(relaxed, task.init, goal, heuristic, SearchOptions(), Deadline.none())
    assert result.status is SearchStatus.SOLVED
    state, reached = task.init, list[int]()
    for op in result.operators:
        state = successor(state, op, task.tolerance)
        reached += [a for a in (near, far) if a in state.atoms and a not in reached]
    assert reached == [near, far] and is_goal(goal, state, task.tolerance)
    assert nearest_atoms(heuristic, state) == ()  # every goal atom holds
    steps = tuple(planner.Step(op.action, op.modality) for op in result.operators)
    assert predict(task, steps).status is Status.VALID  # 13 steps: within the time budget too


def test_a_serialised_search_of_width_two_searches_for_both_atoms_at_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from dataclasses import replace

    from flexrr.deadline import Deadline
    from flexrr.plan import serialise
    from flexrr.plan.heuristic import NumericRelaxation
    from flexrr.plan.search import SearchOptions, SearchStatus

    task = _line_task()
    relaxed = relaxed_task(task)
    goal = planning_goal(relaxed, replace(task.goal, numeric=()))
    stages: list[tuple[int, ...]] = []
    search = serialise.best_first

    def counted(relaxed: RelaxedTask, state: object, stage: PlanningGoal, *rest: object) -> object:
        stages.append(stage.atoms)
        return search(relaxed, state, stage, *rest)  # type: ignore[arg-type]

    monkeypatch.setattr(serialise, "best_first", counted)
    for width, expected in ((1, 2), (2, 1)):
        stages.clear()
        heuristic = NumericRelaxation(relaxed, goal)
        found = serialise.serialised(
            relaxed, task.init, goal, heuristic, SearchOptions(), Deadline.none(), width
        )
        assert found.status is SearchStatus.SOLVED and len(stages) == expected, (width, stages)
    assert stages == [tuple(sorted(goal.atoms))]


def test_a_heuristic_for_a_sub_goal_shares_the_tables_and_answers_as_a_new_one() -> None:
    from flexrr.plan.heuristic import NumericRelaxation

    task = _line_task()
    relaxed = relaxed_task(task)
    whole = planning_goal(relaxed, task.goal)
    sub = PlanningGoal((task.atom_ids["(at far l5)"],), (), (), ())
    base = NumericRelaxation(relaxed, whole)
    shared = base.for_goal(sub)
    assert shared(task.init) == NumericRelaxation(relaxed, sub)(task.init) != base(task.init)
    assert shared.atom_to_ops is base.atom_to_ops and base.goal == whole  # shared, the original unchanged
    bare = NumericRelaxation(relaxed, sub)  # watches no goal form: the budget is foreign to it
    with pytest.raises(ValueError, match="does not watch"):
        bare.for_goal(whole)


def test_a_goal_without_numeric_conditions_needs_no_direction_analysis(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from flexrr.plan.heuristic import NumericRelaxation
    from flexrr.plan.search import SearchStatus, best_first

    task = _line_task()
    relaxed = RelaxedTask(task)
    sub = PlanningGoal((task.atom_ids["(at near l0)"],), (), (), ())

    def refuse(*args: object) -> None:
        raise AssertionError("directions analysed for a goal without forms")

    monkeypatch.setattr(relaxed, "directions", refuse)
    assert best_first(relaxed, task.init, sub, NumericRelaxation(relaxed, sub)).status is SearchStatus.SOLVED
    with pytest.raises(AssertionError, match="directions"):  # a goal with forms still asks
        whole = planning_goal(relaxed, task.goal)
        best_first(relaxed, task.init, whole, NumericRelaxation(relaxed, whole))


def test_the_operators_ready_at_once_are_those_missing_no_precondition() -> None:
    from flexrr.plan.heuristic import NumericRelaxation

    task = _generated("driverlog", 5, 0)
    relaxed = relaxed_task(task)
    heuristic = NumericRelaxation(relaxed, planning_goal(relaxed, task.goal))
    state = task.init
    for _ in range(12):
        remaining, ready = heuristic._missing(state, heuristic.failing(state.values))
        assert sorted(ready) == [o for o, r in enumerate(remaining) if r == 0]
        state = successor(state, next(iter(applicable(relaxed, state))), task.tolerance)


def test_the_relaxed_task_is_compiled_with_the_collector_paused() -> None:
    import gc

    from flexrr.plan.relaxed import gc_paused

    assert gc.isenabled()
    with gc_paused():
        assert not gc.isenabled()
    assert gc.isenabled()
    gc.disable()
    try:
        with gc_paused():
            pass
        assert not gc.isenabled()  # off before: left off
    finally:
        gc.enable()
