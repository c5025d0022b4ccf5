"""Kernel replanning's price: dead-end kernels found by one relaxed exploration, and the race against scratch.

A truck drives l0 → l1 → l2 → l3, 2 units of fuel a leg, with just enough
fuel. Observed at l1 with 1 unit left, every kernel K¹, K² asks for fuel
that no action can give back (a dead end the relaxation proves), while a
tow truck still takes it to the goal: the repair must not search towards
any kernel and must replan from scratch. With a station at l1 the kernel
K¹ is reachable (refuel) and the repair patches the plan with it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import pytest

from flexrr.deadline import Deadline
from flexrr.kernel.race import race
from flexrr.kernel.reach import relaxed_reachable
from flexrr.kernel.regress import compute_kernels
from flexrr.kernel.replan import RepairStatus, ReplanOptions, kernel_goal, kernel_replan
from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.lang.planfile import parse_plan_text
from flexrr.plan import planner
from flexrr.plan.heuristic import NumericRelaxation, planning_goal
from flexrr.simulate.apply import apply
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, bind_plan
from flexrr.task.task import Goal, State, Task

DOMAIN = """
(define (domain truck) (:requirements :typing :fluents)
 (:types place)
 (:constants l3 - place)
 (:predicates (at ?p - place) (road ?a ?b - place) (station ?p - place))
 (:functions (fuel))
 (:action drive :parameters (?a ?b - place)
  :precondition (and (at ?a) (road ?a ?b) (>= (fuel) 2))
  :effect (and (not (at ?a)) (at ?b) (decrease (fuel) 2)))
 (:action refuel :parameters (?a - place)
  :precondition (and (at ?a) (station ?a))
  :effect (assign (fuel) 6))
 (:action tow :parameters (?a - place)
  :precondition (at ?a)
  :effect (and (not (at ?a)) (at l3))))
"""
PLAN = "(drive l0 l1)\n(drive l1 l2)\n(drive l2 l3)\n"


def _case(station: bool) -> tuple[Task, Plan, State]:
    domain = domain_from_text(DOMAIN, "truck.pddl")
    init = "(at l0) (road l0 l1) (road l1 l2) (road l2 l3) (= (fuel) 6)" + (
        " (station l1)" if station else ""
    )
    problem = (
        f"(define (problem p) (:domain truck) (:objects l0 l1 l2 - place) (:init {init}) (:goal (at l3)))"
    )
    task = ground(domain, problem_from_text(problem, domain, "p.pddl"))
    plan = bind_plan(task, parse_plan_text(PLAN, "p.plan"), "p.plan")
    state = apply(task.init, plan[0].action, plan[0].modality)
    values = list(state.values)
    values[task.fluent_ids["(fuel)"]] = 1.0  # a leak: 1 unit left at l1 instead of 4
    return task, plan, State(state.atoms, tuple(values))


@pytest.fixture
def searches(monkeypatch: pytest.MonkeyPatch) -> list[Goal]:
    """The goal of every planner search made (the spy calls the real planner)."""
    seen: list[Goal] = []
    real = planner.plan

    def spy(task: Task, state: State | None = None, goal: Goal | None = None, **kw: Any) -> Any:
        seen.append(task.goal if goal is None else goal)
        return real(task, state, goal, **kw)

    monkeypatch.setattr(planner, "plan", spy)
    return seen


@pytest.mark.parametrize("race_share", [0.0, 0.1])
def test_dead_end_kernels_are_never_searched(searches: list[Goal], race_share: float) -> None:
    task, plan, state = _case(station=False)
    kernels = compute_kernels(task, plan)
    assert predict(task, plan[1:], state).status is not Status.VALID
    options = ReplanOptions(timeout_s=5, scratch_timeout_s=5, lookahead=2, race_share=race_share)
    result = kernel_replan(task, plan, 1, state, kernels, options)
    assert searches == [task.goal]  # scratch only: no search towards K¹ or K²
    assert [(a.kernel, a.status) for a in result.attempts] == [
        (1, "dead-end"),
        (2, "dead-end"),
        (None, "solved"),
    ]
    assert result.status is RepairStatus.REPLANNED and "no kernel reachable" in result.detail
    assert [s.action.schema for s in result.plan] == ["tow"]
    assert predict(task, result.plan, state).status is Status.VALID


@pytest.mark.parametrize("race_share", [0.0, 0.1])
def test_a_reachable_kernel_is_used(searches: list[Goal], race_share: float) -> None:
    task, plan, state = _case(station=True)
    kernels = compute_kernels(task, plan)
    options = ReplanOptions(timeout_s=5, scratch_timeout_s=5, lookahead=2, race_share=race_share)
    result = kernel_replan(task, plan, 1, state, kernels, options)
    assert result.status is RepairStatus.PATCHED and result.kernel is not None
    assert [s.action.schema for s in result.patch] == ["refuel"]
    assert searches[0] == kernel_goal(task, kernels.kernels[result.kernel], state)
    assert predict(task, result.plan, state).status is Status.VALID


def test_one_exploration_agrees_with_one_evaluation_per_kernel() -> None:
    for station in (False, True):
        task, plan, state = _case(station)
        kernels = compute_kernels(task, plan)
        goals = [kernel_goal(task, k, s) for k in kernels.kernels for s in (state, task.init)]
        relaxed = planner.relaxed_task(task)
        alone = [
            NumericRelaxation(relaxed, planning_goal(relaxed, g))(s).h < float("inf")
            for g, s in zip(goals, [state, task.init] * len(kernels.kernels), strict=True)
        ]
        at_once = [
            *relaxed_reachable(task, state, goals[0::2]),
            *relaxed_reachable(task, task.init, goals[1::2]),
        ]
        assert [alone[0::2], alone[1::2]] == [at_once[: len(goals) // 2], at_once[len(goals) // 2 :]]
        assert any(at_once) and (station or not all(at_once))


def _spin(deadline: Deadline, until: Callable[[], bool] = lambda: False) -> bool:
    """Busy work that checks its deadline; True if it ran out of time."""
    while not until():
        if deadline.expired():
            return True
    return False


def test_race_a_quick_patch_wins_and_scratch_does_not_run() -> None:
    ran: list[str] = []

    def scratch(deadline: Deadline) -> str:
        ran.append("scratch")
        return "timeout" if _spin(deadline) else "plan"

    outcome = race(lambda d: "patch", scratch, (5.0, 5.0), 0.1, 0.5)
    assert outcome.kernel_won and outcome.kernel == "patch" and outcome.scratch is None


def test_race_kernels_that_give_up_leave_scratch_its_answer() -> None:
    outcome = race(lambda d: None, lambda d: "plan", (5.0, 5.0), 0.1, 0.0)
    assert not outcome.kernel_won and outcome.kernel is None and outcome.scratch == "plan"


def test_race_scratch_stops_endless_kernel_attempts() -> None:
    stopped = threading.Event()

    def kernels(deadline: Deadline) -> str | None:
        _spin(deadline)  # a search that never ends on its own
        stopped.set()
        return None

    def scratch(deadline: Deadline) -> str:
        t = time.thread_time()
        _spin(deadline, lambda: time.thread_time() - t > 0.05)
        return "plan"

    outcome = race(kernels, scratch, (60.0, 60.0), 0.1, 0.0)
    assert stopped.is_set() and outcome.scratch == "plan" and not outcome.kernel_won
    with pytest.raises(ValueError):
        race(kernels, scratch, (1.0, 1.0), 0.0, 0.0)
