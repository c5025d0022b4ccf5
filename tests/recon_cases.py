"""DMAP cases for the ReCon tests: compacted ZenoTravel plans with random fuel and brute force."""

from __future__ import annotations

import itertools
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

from conftest import BENCHMARKS
from flexrr.lang.flatten import compact
from flexrr.lang.load import load_domain, load_problem
from flexrr.lang.planfile import PlanLine, read_plan_file
from flexrr.simulate.apply import apply
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, Step, bind_plan
from flexrr.task.task import State, Task

ZENO = BENCHMARKS / "trajectories" / "zenotravel"


@lru_cache(maxsize=16)
def compacted_zeno(problem: str) -> tuple[Task, Plan]:
    """A trajectory ZenoTravel problem on the compacted domain (fly with modalities fly/zoom)."""
    domain = compact(load_domain(ZENO / "domain.pddl"))
    task = ground(domain, load_problem(ZENO / f"{problem}.pddl", domain))
    lines = []
    for line in read_plan_file(ZENO / f"{problem}.solution"):
        if line.name in ("fly", "zoom"):
            line = replace(line, name="fly", modality=line.name)
        lines.append(line)
    return task, bind_plan(task, lines)


def zeno_problems() -> list[str]:
    if not ZENO.is_dir():
        return []
    return sorted(p.stem for p in ZENO.glob("pfile*.pddl"))


def state_before(
    task: Task, plan: Plan, step: int, factors: dict[str, float], offsets: dict[str, float] | None = None
) -> State:
    """The nominal state before ``step``, with some fluents multiplied by a factor, some shifted."""
    state = task.init
    for s in plan[:step]:
        state = apply(state, s.action, s.modality)
    values = list(state.values)
    for name, factor in factors.items():
        values[task.fluent_ids[name]] *= factor
    for name, offset in (offsets or {}).items():
        values[task.fluent_ids[name]] += offset
    return State(state.atoms, tuple(values))


@lru_cache(maxsize=64)
def generated_case(domain: str, size: int, seed: int) -> tuple[Task, Plan]:
    """A problem and plan from :mod:`flexrr.generate` on a shipped domain, grounded."""
    from flexrr import domains
    from flexrr.generate import generate
    from flexrr.lang.load import problem_from_text
    from flexrr.lang.planfile import parse_plan_text

    gen = generate(domain, size, seed)
    dom = load_domain(domains.resolve_domain(domain))
    task = ground(dom, problem_from_text(gen.problem_text, dom, gen.name))
    return task, bind_plan(task, parse_plan_text(gen.plan_text, gen.name), gen.name)


def brute_force(task: Task, plan: Plan, step: int, state: State) -> int | None:
    """The fewest modality changes of steps ``step..`` that make the plan valid, by the predictor; None if none."""
    suffix = plan[step:]
    best: int | None = None
    for combo in itertools.product(*(s.action.modalities for s in suffix)):
        changes = sum(1 for s, m in zip(suffix, combo, strict=True) if m.name != s.modality.name)
        if best is not None and changes >= best:
            continue
        candidate = plan[:step] + tuple(Step(s.action, m) for s, m in zip(suffix, combo, strict=True))
        if predict(task, candidate, state, step).status is Status.VALID:
            best = changes
    return best


__all__ = [
    "Path",
    "PlanLine",
    "brute_force",
    "compacted_zeno",
    "generated_case",
    "state_before",
    "zeno_problems",
]


CHAIN_DOMAIN = """
(define (domain chain-rover)
 (:requirements :typing :fluents)
 (:types site)
 (:predicates (at ?s - site) (road ?a ?b - site) (seen ?s - site))
 (:functions (power) (time) (data) (dist ?a ?b - site))
 (:action drive
  :parameters (?a ?b - site)
  :precondition (and (at ?a) (road ?a ?b))
  :effect (and (at ?b) (not (at ?a)))
  :modalities
   ((safe :precondition (>= (power) (* 1 (dist ?a ?b)))
          :effect (and (decrease (power) (* 1 (dist ?a ?b))) (increase (time) (* 3 (dist ?a ?b)))))
    (cruise :precondition (>= (power) (* 2 (dist ?a ?b)))
          :effect (and (decrease (power) (* 2 (dist ?a ?b))) (increase (time) (* 2 (dist ?a ?b)))))
    (agile :precondition (>= (power) (* 4 (dist ?a ?b)))
          :effect (and (decrease (power) (* 4 (dist ?a ?b))) (increase (time) (dist ?a ?b))))))
 (:action look
  :parameters (?s - site)
  :precondition (at ?s)
  :effect (seen ?s)
  :modalities
   ((lr :precondition (>= (power) 1) :effect (and (decrease (power) 1) (increase (data) 1) (increase (time) 1)))
    (hr :precondition (>= (power) 3) :effect (and (decrease (power) 3) (increase (data) 3) (increase (time) 1))))))
"""


def chain_case(seed: int, sites: int) -> tuple[Task, Plan]:
    """A random line of ``sites`` sites, a plan that drives along it and looks at each, numeric goals."""
    import random

    from flexrr.lang.load import domain_from_text, problem_from_text
    from flexrr.lang.planfile import parse_plan_text

    rng = random.Random(seed)
    names = [f"s{k}" for k in range(sites)]
    dists = [rng.randint(1, 9) for _ in range(sites - 1)]
    total = sum(dists)
    power = rng.randint(total + sites, 4 * total + 3 * sites)
    time_limit = rng.randint(total + sites, 3 * total + sites)
    data_min = rng.randint(sites - 1, 3 * (sites - 1))
    init = ["(at s0)", *(f"(road {a} {b})" for a, b in itertools.pairwise(names))]
    init += [f"(= (dist {a} {b}) {d})" for a, b, d in zip(names, names[1:], dists, strict=False)]
    init += [f"(= (power) {power})", "(= (time) 0)", "(= (data) 0)"]
    goal = " ".join(f"(seen {s})" for s in names[1:])
    problem = (
        f"(define (problem chain-{seed}) (:domain chain-rover) (:objects {' '.join(names)} - site)"
        f" (:init {' '.join(init)}) (:goal (and {goal} (<= (time) {time_limit}) (>= (data) {data_min}))))"
    )
    domain = domain_from_text(CHAIN_DOMAIN, "chain.pddl")
    task = ground(domain, problem_from_text(problem, domain, f"chain-{seed}.pddl"))
    steps = []
    for a, b in itertools.pairwise(names):
        steps.append(f"(drive {a} {b}) @{rng.choice(['safe', 'cruise', 'agile'])}")
        steps.append(f"(look {b}) @{rng.choice(['lr', 'hr'])}")
    return task, bind_plan(task, parse_plan_text("\n".join(steps), "chain.plan"))
