"""Small tasks built in code for unit tests."""

from __future__ import annotations

from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.lang.planfile import parse_plan_text
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, bind_plan
from flexrr.task.task import Task

ROVER = """
(define (domain toy-rover)
 (:requirements :typing :fluents :negative-preconditions)
 (:types robot site)
 (:predicates (in ?r - robot ?s - site) (road ?a ?b - site) (seen ?s - site) (busy ?r - robot))
 (:functions (power ?r - robot) (time) (dist ?a ?b - site) (speed ?r - robot) (x) (y) (k))
 (:action drive
  :parameters (?r - robot ?a ?b - site)
  :precondition (and (in ?r ?a) (road ?a ?b) (not (busy ?r)))
  :effect (and (in ?r ?b) (not (in ?r ?a)))
  :modalities
   ((slow :precondition (>= (power ?r) (dist ?a ?b))
          :effect (and (decrease (power ?r) (dist ?a ?b)) (increase (time) (* 2 (/ (dist ?a ?b) (speed ?r))))))
    (fast :precondition (>= (power ?r) (* 3 (dist ?a ?b)))
          :effect (and (decrease (power ?r) (* 3 (dist ?a ?b))) (increase (time) (/ (dist ?a ?b) (speed ?r)))))))
 (:action look
  :parameters (?r - robot ?s - site)
  :precondition (in ?r ?s)
  :effect (and (seen ?s) (increase (time) 1)))
 (:action work
  :parameters (?r - robot)
  :precondition ()
  :effect (busy ?r))
 (:action swap
  :parameters ()
  :precondition ()
  :effect (and (assign (x) (y)) (assign (y) (x))))
 (:action scale
  :parameters ()
  :precondition ()
  :effect (and (scale-up (x) 3) (scale-down (y) 2)))
 (:action ratio
  :parameters ()
  :precondition (> (/ (x) (k)) 0)
  :effect (increase (time) 1))
 (:action stay
  :parameters (?r - robot ?s - site)
  :precondition (in ?r ?s)
  :effect (and (not (in ?r ?s)) (in ?r ?s))))
"""

PROBLEM = """
(define (problem toy-1) (:domain toy-rover)
 (:objects r1 - robot a b c - site)
 (:init (in r1 a) (road a b) (road b c)
        (= (power r1) 100) (= (time) 0) (= (dist a b) 10) (= (dist b c) 20) (= (speed r1) 5)
        (= (x) 1) (= (y) 2) (= (k) 0))
 (:goal (and (seen c) (>= (power r1) 0) (<= (time) 100))))
"""


def toy_task(problem: str = PROBLEM, domain: str = ROVER, tolerance: float = 1e-9) -> Task:
    dom = domain_from_text(domain, "toy-domain.pddl")
    return ground(dom, problem_from_text(problem, dom, "toy-problem.pddl"), tolerance=tolerance)


def toy_plan(task: Task, text: str) -> Plan:
    return bind_plan(task, parse_plan_text(text, "toy.plan"), "toy.plan")
