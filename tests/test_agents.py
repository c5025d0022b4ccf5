"""Agent decomposition of the skeleton search (flexrr.plan.agents): who the agents are, who gets which goal,
and that the parts planned in turn make one skeleton that applies and reaches the goal."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flexrr import domains
from flexrr.deadline import Deadline
from flexrr.lang.load import domain_from_text, load_domain, problem_from_text
from flexrr.plan.agents import Decomposition, agent_objects, decomposed
from flexrr.plan.allocate import Budgeted, _Allocator, _heuristics, plan_then_allocate, skeleton_goal
from flexrr.plan.costs import budgets, operator_costs, spending
from flexrr.plan.heuristic import planning_goal
from flexrr.plan.planner import PlanStatus, plan, relaxed_task
from flexrr.plan.search import SearchOptions, SearchStatus, is_goal
from flexrr.plan.step import applicable, successor
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.task import State, Task


def _generated(domain_name: str, size: int, seed: int, hard: bool = False) -> Task:
    from flexrr.generate import generate

    case = generate(domain_name, size, seed, hard=hard)
    domain = load_domain(domains.resolve_domain(case.domain))
    return ground(domain, problem_from_text(case.problem_text, domain, "gen.pddl"))


def _zeno(planes: dict[str, str], people: dict[str, tuple[str, str]], cities: int, bound: float) -> Task:
    """A ZenoTravel problem on the shipped domain: planes at cities, people from a city to another, cities
    c1..cN on a line (distance 100 per hop), a time budget."""
    domain = load_domain(domains.resolve_domain("zenotravel"))
    names = [f"c{i}" for i in range(1, cities + 1)]
    dist = " ".join(
        f"(= (distance {a} {b}) {100 * abs(i - j) or 100})"
        for i, a in enumerate(names)
        for j, b in enumerate(names)
    )
    init = [f"(located {p} {c})" for p, c in planes.items()] + [
        f"(located {p} {c})" for p, (c, _) in people.items()
    ]
    for p in planes:
        init += [
            f"(= (fuel {p}) 5000) (= (capacity {p}) 5000) (= (onboard {p}) 0) (= (cruise-burn {p}) 2)",
            f"(= (zoom-burn {p}) 4) (= (inv-cruise-speed {p}) 10) (= (inv-zoom-speed {p}) 6)",
        ]
    goal = " ".join(f"(located {p} {d})" for p, (_, d) in people.items())
    text = f"""(define (problem z) (:domain zeno-travel)
      (:objects {" ".join(planes)} - aircraft {" ".join(people)} - person {" ".join(names)} - city)
      (:init {" ".join(init)} {dist} (= (total-fuel-used) 0) (= (time-spent) 0) (= (cost) 0))
      (:goal (and {goal} (< (time-spent) {bound}))))"""
    return ground(domain, problem_from_text(text, domain, "z.pddl"))


def _decomposition(task: Task) -> tuple[Decomposition, Budgeted]:
    relaxed = relaxed_task(task)
    target = planning_goal(relaxed, task.goal)
    spend = budgets(relaxed, target, task.init.values)
    skeleton = skeleton_goal(relaxed, target, spend)
    costs = operator_costs(relaxed, spend, task.init.values)
    return (
        Decomposition(relaxed, task.init, skeleton, costs, agent_objects(task)),
        Budgeted(task, relaxed, task.init, task.goal, target, spend),
    )


def test_the_agents_are_the_objects_every_action_names_one_of() -> None:
    assert agent_objects(_generated("zenotravel", 8, 0)) == ("f1", "f2")
    assert agent_objects(_generated("zenotravel", 4, 0)) == ()  # one aircraft: nothing to decompose
    assert agent_objects(_generated("rover", 10, 0)) == ()  # one robot
    assert agent_objects(_generated("driverlog", 10, 0)) == ()  # walking names no truck, loading no driver


def test_contact_gives_a_passenger_the_nearest_aircraft_and_delivery_the_cheapest_trip() -> None:
    # f1 waits at c1, f2 at c5; p1 waits at c2 for c5: f1 is nearer (one hop), but f2 must fly to c5 anyway
    task = _zeno({"f1": "c1", "f2": "c5"}, {"p1": ("c2", "c5"), "p2": ("c4", "c5")}, 5, 1e6)
    dec, _ = _decomposition(task)
    atom = {task.atoms[a]: a for a in dec.pending}
    contact = dec.assignment(0)
    assert contact is not None
    assert atom["(located p1 c5)"] in contact[0]  # f1 reaches p1 first
    assert atom["(located p2 c5)"] in contact[1]  # f2 reaches p2 first
    assert dec.assignment(0) == contact  # rounds repeat
    spread = {str(dec.assignment(r)) for r in range(2, 12)}
    assert len(spread) > 1  # later rounds draw other assignments


def test_the_parts_planned_in_turn_apply_and_reach_the_skeleton_goal() -> None:
    task = _generated("zenotravel", 12, 2)
    _, problem = _decomposition(task)
    run = _Allocator(problem, Deadline.after(30), None, None)
    costs = operator_costs(problem.relaxed, problem.spend, task.init.values)
    spent = spending(problem.relaxed, problem.spend)
    found = run.search("agf", costs, spent, Deadline.after(30), 0)
    assert found.status is SearchStatus.SOLVED
    state: State = task.init
    for op in found.operators:
        assert op in applicable(problem.relaxed, state)
        state = successor(state, op, task.tolerance)
    assert is_goal(run.skeleton, state, task.tolerance)
    owners = [next(a for a in ("f1", "f2") if a in op.action.args) for op in found.operators]
    assert owners == sorted(owners)  # f1's part, then f2's


def test_a_goal_no_agent_reaches_alone_is_left_to_the_whole_fleet() -> None:
    # c1-c2 is f1's only link, c2-c3 f2's: p1 from c1 to c3 changes planes at c2
    text = TWO_LINKS.replace("GOAL", "(at-p p1 c3)")
    domain = domain_from_text(TWO_LINKS_DOMAIN, "two.pddl")
    task = ground(domain, problem_from_text(text, domain, "two-p.pddl"))
    dec, problem = _decomposition(task)
    assert agent_objects(task) == ("f1", "f2")
    assert dec.assignment(0) is None
    result = decomposed(
        dec,
        task.init,
        0,
        lambda relaxed, goal, sub: _heuristics("ff2", relaxed, goal, sub),
        SearchOptions(),
        operator_costs(problem.relaxed, problem.spend, task.init.values),
        Deadline.after(5),
    )
    assert result.status is not SearchStatus.SOLVED and not result.operators
    found = plan(task, timeout_s=30)  # the other configurations plan for the fleet
    assert found.status is PlanStatus.SOLVED
    assert predict(task, found.plan).status is Status.VALID


TWO_LINKS_DOMAIN = """
(define (domain two-links)
  (:requirements :typing :fluents :multi-modality)
  (:types plane person city)
  (:predicates (at ?f - plane ?c - city) (at-p ?p - person ?c - city) (in ?p - person ?f - plane)
               (link ?f - plane ?a ?b - city))
  (:functions (time))
  (:action fly :parameters (?f - plane ?a ?b - city) :precondition (and (at ?f ?a) (link ?f ?a ?b))
    :effect (and (not (at ?f ?a)) (at ?f ?b))
    :modalities ((fast :effect (increase (time) 1)) (slow :effect (increase (time) 2))))
  (:action board :parameters (?p - person ?f - plane ?c - city) :precondition (and (at-p ?p ?c) (at ?f ?c))
    :effect (and (not (at-p ?p ?c)) (in ?p ?f) (increase (time) 1)))
  (:action debark :parameters (?p - person ?f - plane ?c - city) :precondition (and (in ?p ?f) (at ?f ?c))
    :effect (and (not (in ?p ?f)) (at-p ?p ?c) (increase (time) 1))))
"""
TWO_LINKS = """
(define (problem two) (:domain two-links)
  (:objects f1 f2 - plane p1 - person c1 c2 c3 - city)
  (:init (at f1 c1) (at f2 c3) (at-p p1 c1) (link f1 c1 c2) (link f1 c2 c1) (link f2 c2 c3) (link f2 c3 c2)
         (= (time) 0))
  (:goal (and GOAL (< (time) 100))))
"""


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    starts=st.lists(st.integers(1, 5), min_size=2, max_size=3),
    trips=st.lists(st.tuples(st.integers(1, 5), st.integers(1, 5)), min_size=1, max_size=4),
    bound=st.sampled_from([1e6, 3000.0, 1500.0]),
)
def test_every_plan_of_a_decomposed_fleet_is_valid(
    starts: list[int], trips: list[tuple[int, int]], bound: float
) -> None:
    planes = {f"f{i + 1}": f"c{c}" for i, c in enumerate(starts)}
    people = {f"p{i + 1}": (f"c{a}", f"c{b if b != a else a % 5 + 1}") for i, (a, b) in enumerate(trips)}
    task = _zeno(planes, people, 5, bound)
    dec, problem = _decomposition(task)
    outcome = plan_then_allocate(problem, Deadline.after(20), configs=(("agf", 0.5), ("agw", 0.5)), rounds=3)
    if outcome.plan is not None:  # whatever the rounds found reaches the goal, budget included
        assert predict(task, outcome.plan).status is Status.VALID
    for round_ in range(3):
        run = _Allocator(problem, Deadline.after(20), None, None)
        costs = operator_costs(problem.relaxed, problem.spend, task.init.values)
        found = run.search("agf", costs, spending(problem.relaxed, problem.spend), Deadline.after(20), round_)
        if found.status is SearchStatus.SOLVED:
            state: State = task.init
            for op in found.operators:
                assert op in applicable(problem.relaxed, state)
                state = successor(state, op, task.tolerance)
            assert is_goal(run.skeleton, state, task.tolerance)
    assert dec.assignment(0) is not None  # every passenger can be carried by any aircraft


@pytest.mark.parametrize("size,seed", [(11, 1), (12, 2), (13, 2)])
def test_generated_zenotravel_that_no_fleet_search_allocated_is_solved_with_a_valid_plan(
    size: int, seed: int
) -> None:
    # the whole-fleet skeletons of these spend 1.03-1.5 of a budget; each aircraft's own part does not
    task = _generated("zenotravel", size, seed)
    result = plan(task, timeout_s=60)
    assert result.status is PlanStatus.SOLVED
    assert result.detail.startswith("skeleton (ag")
    assert predict(task, result.plan).status is Status.VALID
