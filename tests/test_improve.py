"""Plan post-processing: pairs of steps that cancel are dropped where the plan stays valid and ends the same."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.plan.improve import cancel_pairs
from flexrr.plan.planner import relaxed_task
from flexrr.plan.relaxed import Operator
from flexrr.plan.step import successor
from flexrr.task.ground import ground
from flexrr.task.task import State, Task

DOMAIN = """
(define (domain cnt)
  (:types counter)
  (:predicates (lit))
  (:functions (value ?c - counter))
  (:action up :parameters (?c - counter) :precondition (and (<= (value ?c) 3)) :effect (and (increase (value ?c) 1)))
  (:action down :parameters (?c - counter) :precondition (and (>= (value ?c) 1)) :effect (and (decrease (value ?c) 1)))
  (:action light :parameters (?c - counter) :precondition (and (>= (value ?c) 2)) :effect (and (lit))))
"""
PROBLEM = """(define (problem p) (:domain cnt) (:objects a b - counter)
  (:init (= (value a) 1) (= (value b) 1)) (:goal (and (lit))))"""


def _task() -> tuple[Task, dict[str, Operator]]:
    domain = domain_from_text(DOMAIN, "cnt.pddl")
    task = ground(domain, problem_from_text(PROBLEM, domain, "p.pddl"))
    return task, {op.action.name: op for op in relaxed_task(task).operators}


def _applies(task: Task, op: Operator, state: State) -> bool:
    return op.action.pre_pos <= state.atoms and all(
        c.holds(state.values, task.tolerance) for c in op.modality.preconditions
    )


def _replay(task: Task, plan: list[Operator]) -> State | None:
    """The final state, or None when a step does not apply."""
    state = task.init
    for op in plan:
        if not _applies(task, op, state):
            return None
        state = successor(state, op, task.tolerance)
    return state


def test_an_increment_and_its_later_decrement_are_dropped_together() -> None:
    task, ops = _task()
    plan = [ops["(up b)"], ops["(up a)"], ops["(light a)"], ops["(down b)"]]
    assert cancel_pairs(plan, task.init, task.tolerance) == [ops["(up a)"], ops["(light a)"]]


def test_a_pair_stays_when_a_step_between_needs_it() -> None:
    task, ops = _task()
    plan = [ops["(up a)"], ops["(light a)"], ops["(down a)"]]  # light a needs a ≥ 2, which up a made
    assert cancel_pairs(plan, task.init, task.tolerance) == plan


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.sampled_from(["(up a)", "(down a)", "(up b)", "(down b)", "(light a)", "(light b)"]), max_size=30
    )
)
def test_the_shortened_plan_applies_and_ends_where_the_plan_did(names: list[str]) -> None:
    task, ops = _task()
    plan: list[Operator] = []
    state = task.init
    for name in names:  # the steps that apply where they come: a valid plan
        op = ops[name]
        if _applies(task, op, state):
            plan.append(op)
            state = successor(state, op, task.tolerance)
    shorter = cancel_pairs(plan, task.init, task.tolerance)
    end = _replay(task, shorter)
    assert end is not None
    assert end.atoms == state.atoms and end.values == state.values
    assert len(shorter) <= len(plan) and (len(plan) - len(shorter)) % 2 == 0
