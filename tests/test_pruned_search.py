"""Eager greedy search on helpful successors only, with numeric helpful actions (the counters configuration)."""

from __future__ import annotations

from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.plan import planner
from flexrr.plan.heuristic import NumericRelaxation, planning_goal
from flexrr.plan.planner import PlanStatus, plan, relaxed_task
from flexrr.plan.search import SearchOptions, SearchStatus, best_first, greedy, is_goal
from flexrr.plan.step import successor
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.task import Task

# IPC-2023 counters (Francès and Geffner's domain, numeric version by Scala and Ramirez)
COUNTERS = """
(define (domain fn-counters)
  (:types counter)
  (:functions (value ?c - counter) (max_int))
  (:action increment :parameters (?c - counter)
    :precondition (and (<= (+ (value ?c) 1) (max_int)))
    :effect (and (increase (value ?c) 1)))
  (:action decrement :parameters (?c - counter)
    :precondition (and (>= (value ?c) 1))
    :effect (and (decrease (value ?c) 1))))
"""

# a rate that starts at zero: moving the value is the relaxed plan's choice, and changes nothing yet
RATE = """
(define (domain rate)
  (:functions (value) (rate))
  (:action faster :precondition (and (< (rate) 2)) :effect (and (increase (rate) 1)))
  (:action step :effect (and (increase (value) (rate)))))
"""


# a goal atom behind a numeric precondition that two operators raise (as a goal action of a view is)
GATE = """
(define (domain gate)
  (:predicates (open))
  (:functions (a) (b))
  (:action push-a :effect (and (increase (a) 1)))
  (:action push-b :effect (and (increase (b) 1)))
  (:action unlock :precondition (and (>= (+ (a) (b)) 2)) :effect (and (open))))
"""


def _counters(n: int, max_int: int, goal_value: int | None = None) -> Task:
    """``n`` counters in reverse order (the IPC instances' start), each to be below the next; or, with
    ``goal_value``, one counter that must reach it."""
    names = " ".join(f"c{i}" for i in range(n))
    init = " ".join(f"(= (value c{i}) {2 * (n - 1 - i)})" for i in range(n))
    if goal_value is None:
        goal = " ".join(f"(<= (+ (value c{i}) 1) (value c{i + 1}))" for i in range(n - 1))
    else:
        goal = f"(>= (value c0) {goal_value})"
    text = f"""(define (problem p) (:domain fn-counters) (:objects {names} - counter)
      (:init (= (max_int) {max_int}) {init}) (:goal (and {goal})))"""
    domain = domain_from_text(COUNTERS, "counters.pddl")
    return ground(domain, problem_from_text(text, domain, "p.pddl"))


def _rate_task() -> Task:
    domain = domain_from_text(RATE, "rate.pddl")
    text = "(define (problem p) (:domain rate) (:init (= (value) 0) (= (rate) 0)) (:goal (>= (value) 3)))"
    return ground(domain, problem_from_text(text, domain, "p.pddl"))


def _pruned(task: Task, max_nodes: int, deep: bool = True) -> tuple[SearchStatus, int, tuple[str, ...]]:
    """The portfolio's pruned search (with ``deep``, as the planner runs it); the plan's final state checked."""
    relaxed = relaxed_task(task)
    goal = planning_goal(relaxed, task.goal)
    h = NumericRelaxation(relaxed, goal, numeric_helpful=True)
    options = SearchOptions(key=greedy, lazy=False, prune=True, deep_ties=deep, max_nodes=max_nodes)
    result = best_first(relaxed, task.init, goal, [h], options)
    state = task.init
    for op in result.operators:
        state = successor(state, op, task.tolerance)
    if result.status is SearchStatus.SOLVED:
        assert is_goal(goal, state, task.tolerance)
    return result.status, result.expanded, tuple(op.action.name for op in result.operators)


def test_numeric_helpful_actions_name_every_raiser_of_a_failing_condition() -> None:
    task = _counters(4, 8)
    relaxed = relaxed_task(task)
    goal = planning_goal(relaxed, task.goal)
    chosen = {op.action.name for op in NumericRelaxation(relaxed, goal)(task.init).preferred}
    every = {
        op.action.name for op in NumericRelaxation(relaxed, goal, numeric_helpful=True)(task.init).preferred
    }
    # the relaxed plan supports each link c_i + 1 <= c_i+1 by one of its two raisers, the same way for all
    assert len(chosen) == 3
    assert chosen < every
    assert every == {f"(increment c{i})" for i in (1, 2, 3)} | {f"(decrement c{i})" for i in (0, 1, 2)}


def test_numeric_helpful_actions_raise_failing_preconditions_too() -> None:
    domain = domain_from_text(GATE, "gate.pddl")
    text = "(define (problem p) (:domain gate) (:init (= (a) 0) (= (b) 0)) (:goal (open)))"
    task = ground(domain, problem_from_text(text, domain, "p.pddl"))
    relaxed = relaxed_task(task)
    goal = planning_goal(relaxed, task.goal)
    chosen = {op.action.name for op in NumericRelaxation(relaxed, goal)(task.init).preferred}
    every = {
        op.action.name for op in NumericRelaxation(relaxed, goal, numeric_helpful=True)(task.init).preferred
    }
    assert len(chosen) == 1 and every == {"(push-a)", "(push-b)"}


def test_pruned_search_solves_the_counters_chain_where_lazy_search_does_not() -> None:
    task = _counters(8, 16)
    status, expanded, _ = _pruned(task, 2000)  # the plan's final state is checked in _pruned
    assert status is SearchStatus.SOLVED and expanded < 2000
    relaxed = relaxed_task(task)
    goal = planning_goal(relaxed, task.goal)
    lazy = best_first(
        relaxed, task.init, goal, [NumericRelaxation(relaxed, goal)], SearchOptions(max_nodes=2000)
    )
    assert lazy.status is SearchStatus.TIMEOUT  # the node budget, not the clock


def test_deeper_ties_in_turn_cross_plateaus_that_breadth_first_ties_do_not() -> None:
    task = _counters(16, 32)  # IPC-2023 counters p09's size and start
    deep, deep_nodes, _ = _pruned(task, 4000)
    breadth, _, _ = _pruned(task, 4000, deep=False)
    assert deep is SearchStatus.SOLVED and deep_nodes < 4000
    assert breadth is SearchStatus.TIMEOUT  # the node budget: breadth-first ties need ~20,000 expansions


def test_a_pruned_search_that_runs_out_of_states_proves_nothing() -> None:
    # value 5 is out of reach below max_int 3, but the relaxation (a condition that holds keeps holding)
    # does not see it: the complete search exhausts the states and proves it, the pruned one must not
    task = _counters(1, 3, goal_value=5)
    relaxed = relaxed_task(task)
    goal = planning_goal(relaxed, task.goal)
    complete = best_first(relaxed, task.init, goal, [NumericRelaxation(relaxed, goal)])
    assert complete.status is SearchStatus.UNSOLVABLE
    status, _, _ = _pruned(task, 1000)
    assert status is SearchStatus.TIMEOUT


def test_a_helpful_operator_that_changes_nothing_leaves_the_others_generated() -> None:
    status, _, steps = _pruned(_rate_task(), 100)
    assert status is SearchStatus.SOLVED
    assert steps[0] == "(faster)" and "(step)" in steps


def test_the_numeric_portfolio_ends_with_a_complete_search() -> None:
    configs = planner.portfolio(relaxed_task(_counters(4, 8)))
    assert configs is planner.NUMERIC_PORTFOLIO
    assert any(c.pruned for c in configs) and not configs[-1].pruned


def test_the_default_planner_solves_counters_with_a_valid_plan() -> None:
    task = _counters(12, 24)  # IPC-2023 counters p06's size and start
    result = plan(task, timeout_s=60)
    assert result.status is PlanStatus.SOLVED
    assert predict(task, result.plan).status is Status.VALID
