"""Plan, then allocate: a skeleton for the goal without its budgets, modalities from ReCon.

A goal with budgets — upper bounds on time or fuel used, a lower bound on
the power left — asks for the right modalities at every step, and a forward
search cannot see a budget coming (the relaxation never runs out). But once
the actions are fixed, choosing their modalities is a DMAP, and ReCon
(:func:`flexrr.recon.reconfigure.reconfigure`, from step 0) solves it
exactly and quickly. So:

1. **Skeleton.** Greedy search for the goal with its budget conditions
   dropped, each operator costed by the fraction of each budget it spends
   (:mod:`flexrr.plan.costs`; ties go to the cheaper path), states told apart
   without the budget fluents (so the modalities of one action lead to one
   state: the cheapest is kept). Several configurations are tried in turn,
   since which skeleton a heuristic yields matters more than how fast:

   * ``gc`` — goal count: with cost tie-breaking, a uniform-cost search from
     one goal reached to the next (on routing tasks, nearest goal first);
   * ``ff2`` — h_FF with unit costs and with budget costs, alternating;
   * ``wa2`` — lazy weighted A* (w = 2) on h_FF with budget costs: slower,
     and its skeletons spend less.

   Then the same again with each budget's weight in the costs perturbed
   (by a factor in [1/2, 2] drawn from a generator seeded with the round
   number, so runs repeat), until the time is up: which budget binds is
   not known in advance, and another weighting gives another skeleton.

2. **Elimination.** Steps the skeleton goal does not need are dropped
   (:func:`flexrr.plan.improve.eliminate`), which spends less of every budget.
3. **Allocation.** ReCon assigns the modalities against the full goal,
   budgets included; its answer is checked by the predictor.

None of this can prove a task unsolvable; :func:`flexrr.plan.planner.plan`
falls back on the complete search for that.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from flexrr.plan.costs import Budgets, operator_costs
from flexrr.plan.heuristic import GoalCount, Heuristic, NumericRelaxation, PlanningGoal
from flexrr.plan.improve import eliminate
from flexrr.plan.relaxed import Operator, RelaxedTask, ge_forms
from flexrr.plan.search import SearchResult, SearchStatus, best_first, greedy, relevant_fluents, weighted
from flexrr.recon.reconfigure import reconfigure
from flexrr.recon.result import Answer
from flexrr.simulate.predict import predict
from flexrr.task.plan import Plan, Step
from flexrr.task.task import Goal, State, Task

#: Skeleton configurations in the order tried in each round, with the share of the remaining time each may use.
CONFIGS: tuple[tuple[str, float], ...] = (("gc", 0.25), ("ff2", 0.4), ("wa2", 0.5))
#: Rounds of configurations (the first with unit weights, the others perturbed).
ROUNDS = 6
#: Time for one allocation, at most (ReCon answers most skeletons in milliseconds).
ALLOCATION_S = 2.0


@dataclass(frozen=True, slots=True)
class Outcome:
    """What plan-then-allocate achieved: a valid plan or none, and the work it took."""

    plan: Plan | None
    expanded: int
    generated: int
    evaluated: int
    detail: str


def skeleton_goal(relaxed: RelaxedTask, goal: PlanningGoal, spend: Budgets) -> PlanningGoal:
    """``goal`` without the conditions whose every ≥-form is a budget."""
    budget = set(spend.forms)
    kept = tuple(c for c in goal.conditions if not all(relaxed.form_id(f) in budget for f in ge_forms(c)))
    forms = tuple(dict.fromkeys(relaxed.form_id(f) for c in kept for f in ge_forms(c)))
    return PlanningGoal(goal.atoms, goal.neg_atoms, forms, kept)


def skeleton_key(relaxed: RelaxedTask, goal: PlanningGoal, spend: Budgets) -> tuple[int, ...]:
    """The fluents that tell skeleton states apart: the relevant ones, less those the budgets read."""
    budget_fluents: set[int] = set()
    for f in spend.forms:
        budget_fluents |= relaxed.forms[f][0].fluents()
    return tuple(f for f in relevant_fluents(relaxed, goal) if f not in budget_fluents)


def _heuristics(
    name: str, relaxed: RelaxedTask, goal: PlanningGoal, costs: Sequence[float]
) -> list[Heuristic]:
    if name == "gc":
        return [GoalCount(relaxed, goal)]
    if name == "ff2":
        return [NumericRelaxation(relaxed, goal, "hff"), NumericRelaxation(relaxed, goal, "hff", costs=costs)]
    if name == "wa2":
        return [NumericRelaxation(relaxed, goal, "hff", costs=costs)]
    raise ValueError(f"unknown skeleton configuration {name!r}")


def allocate(task: Task, goal: Goal, state: State, steps: Plan, timeout_s: float) -> Plan | None:
    """The skeleton ``steps`` with modalities that reach ``goal`` from ``state``, or None (ReCon, step 0)."""
    target = task if goal is task.goal else replace(task, goal=goal)
    if not steps:
        return steps if predict(target, steps, state).valid else None
    result = reconfigure(
        target, steps, 0, state, backend="auto", timeout_s=max(0.05, timeout_s), minimal_change=False
    )
    if result.status in (Answer.ALREADY_VALID, Answer.RECONFIGURED) and result.plan is not None:
        return result.plan
    return None


def plan_then_allocate(
    task: Task,
    relaxed: RelaxedTask,
    start: State,
    goal: Goal,
    target: PlanningGoal,
    spend: Budgets,
    deadline: float,
    progress: Callable[[int, float], None] | None = None,
    configs: Sequence[tuple[str, float]] = CONFIGS,
    rounds: int = ROUNDS,
    max_nodes: int | None = None,
) -> Outcome:
    """Try each skeleton configuration in turn until one allocates; see the module's docstring."""
    skeleton = skeleton_goal(relaxed, target, spend)
    key = skeleton_key(relaxed, skeleton, spend)
    tol = task.tolerance
    expanded = generated = evaluated = 0
    notes: list[str] = []
    for round_ in range(rounds):
        weights = _weights(round_, len(spend.forms))
        costs = operator_costs(relaxed, spend, start.values, weights=weights)
        for name, share in configs:
            left = deadline - time.perf_counter()
            if left <= 0.05:
                return Outcome(None, expanded, generated, evaluated, "; ".join(notes))
            found = best_first(
                relaxed,
                start,
                skeleton,
                _heuristics(name, relaxed, skeleton, costs),
                key=weighted(2.0) if name == "wa2" else greedy,
                lazy=True,
                preferred=True,
                timeout_s=left * share,
                max_nodes=max_nodes,
                progress=progress,
                costs=costs,
                key_fluents=key,
            )
            expanded += found.expanded
            generated += found.generated
            evaluated += found.evaluated
            tag = f"{name}/{round_}"
            if found.status is not SearchStatus.SOLVED:
                notes.append(f"{tag}: no skeleton ({found.status.value})")
                continue
            for label, ops in _candidates(found, start, skeleton, tol):
                left = deadline - time.perf_counter()
                if left <= 0.05:
                    break
                steps = tuple(Step(op.action, op.modality) for op in ops)
                allocated = allocate(task, goal, start, steps, min(ALLOCATION_S, left))
                if allocated is not None:
                    detail = f"skeleton ({tag}, {label}, {len(ops)} steps) with modalities allocated by ReCon"
                    return Outcome(allocated, expanded, generated, evaluated, detail)
            notes.append(f"{tag}: skeleton of {len(found.operators)} steps, no allocation")
    return Outcome(None, expanded, generated, evaluated, "; ".join(notes))


def _weights(round_: int, count: int) -> list[float] | None:
    """Unit weights in round 0; afterwards each weight a factor in [1/2, 2], seeded by the round."""
    if round_ == 0:
        return None
    rng = random.Random(f"flexrr.plan.allocate/{round_}")
    return [math.exp(rng.uniform(-math.log(2.0), math.log(2.0))) for _ in range(count)]


def _candidates(
    found: SearchResult, start: State, goal: PlanningGoal, tol: float
) -> list[tuple[str, Sequence[Operator]]]:
    """The skeleton after action elimination, then as found (when elimination changed it)."""
    shorter = eliminate(found.operators, start, goal, tol)
    if len(shorter) == len(found.operators):
        return [("as found", found.operators)]
    return [("eliminated", shorter), ("as found", found.operators)]
