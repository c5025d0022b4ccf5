"""A cost accumulator that a problem leaves undefined starts at 0, with a warning (fo-counters p02-p20)."""

from __future__ import annotations

import pytest

from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.lang.model import Domain, Problem
from flexrr.plan.planner import PlanStatus, plan
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground

DOMAIN = """(define (domain acc) (:requirements :typing :fluents)
  (:types c) (:predicates (done ?x - c)) (:functions (total-cost) (value ?x - c))
  (:action bump :parameters (?x - c) :precondition (PRE)
   :effect (and (increase (value ?x) 1) (increase (total-cost) 1))))"""
PROBLEM = """(define (problem p) (:domain acc) (:objects a b - c)
  (:init (= (value a) 0) (= (value b) 0)) (:goal (and (>= (value a) 2) (>= (value b) 1))) METRIC)"""


def _task(pre: str = ">= 10 (value ?x)", metric: str = "") -> tuple[Domain, Problem]:
    domain = domain_from_text(DOMAIN.replace("PRE", pre), "acc.pddl")
    problem = problem_from_text(PROBLEM.replace("METRIC", metric), domain, "p.pddl")
    return domain, problem


@pytest.mark.parametrize("metric", ["", "(:metric minimize (total-cost))"])
def test_an_unread_undefined_accumulator_starts_at_zero_with_a_warning(metric: str) -> None:
    domain, problem = _task(metric=metric)
    assert any("(total-cost) is never initialised" in w and w.startswith("p.pddl:") for w in problem.warnings)
    task = ground(domain, problem)
    result = plan(task, task.init, task.goal, timeout_s=10)
    assert result.status is PlanStatus.SOLVED
    prediction = predict(task, result.plan)
    assert prediction.status is Status.VALID
    assert prediction.final_state.values[task.fluent_ids["(total-cost)"]] == len(result.plan) == 3


def test_an_accumulator_that_a_condition_reads_stays_undefined() -> None:
    domain, problem = _task(pre="<= (total-cost) 10")
    assert not any("never initialised" in w for w in problem.warnings)
    task = ground(domain, problem)
    assert plan(task, task.init, task.goal, timeout_s=10).status is PlanStatus.UNSOLVABLE
