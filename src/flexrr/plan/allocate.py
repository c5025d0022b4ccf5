"""Plan, then allocate: a skeleton for the goal without its budgets, modalities from ReCon.

A goal with budgets — upper bounds on time or fuel used, a lower bound on
the power left — asks for the right modalities at every step, and a forward
search cannot see a budget coming (the relaxation never runs out). But once
the actions are fixed, choosing their modalities is a DMAP, and ReCon
(:func:`flexrr.recon.reconfigure.reconfigure`, from step 0) solves it
exactly and quickly. So:

1. **Skeleton.** Greedy search for the goal with its budget conditions
   dropped, each step costed by the fractions of the budgets it spends
   (:mod:`flexrr.plan.costs`; successors are generated cheapest first, and
   ties go to the path that spent least), states told apart without the
   budget fluents (so the modalities of one action that change nothing
   else lead to one state: the cheapest is kept), and a state dropped when
   one already reached differs only by being better on a fluent where more
   is better (more fuel: :func:`skeleton_dominance`). Several
   configurations are tried in turn, since which skeleton a heuristic
   yields matters more than how fast:

   * ``agf``, ``agw`` — agent decomposition (:mod:`flexrr.plan.agents`),
     where every action names exactly one object of some type (the
     aircraft): each goal atom given to one agent, each agent's part
     planned alone and in turn, with ``ff2``'s search (``agf``) or
     ``wa5``'s (``agw``). A search over one aircraft and its passengers
     finds routes as cheap as the generator's where every search over the
     whole fleet spends 1.03–1.5 of a budget (ZenoTravel n11 s1, n12 s2,
     n13 s2 and n11 s2 allocate in under a second); they run alone, round
     after round, for :data:`AGENT_SHARE` of the time (unless their first
     searches find no skeleton), each round with another assignment;
   * ``ser`` — goal serialisation (:mod:`flexrr.plan.serialise`): h_FF with
     budget costs for one goal atom at a time, the nearest first, as the
     generated DriverLog plans are built; short searches with cheap
     evaluations, so the large transport tasks get a skeleton (DriverLog
     n15-n30: 0.3-5 s where the others find none in 10 s), and a frugal one
     (n15 s0: 0.78 of the fuel budget where ``ff2``'s needs 1.42);
   * ``ser2`` — the same two goal atoms at a time (a truck collects a
     second package on its way: DriverLog n20 s0 allocates with it alone);
   * ``ff2`` — h_FF with unit costs and with budget costs, alternating;
   * ``wa2`` — lazy weighted A* (w = 2) on h_FF with budget costs: slower,
     and its skeletons spend less;
   * ``lac``, ``la`` — greedy search on h_FF with budget costs (``lac``) or
     alternating with unit costs (``la``), each expanded state also
     followed along its relaxed plan as far as it applies (YAHSP's
     lookahead): few evaluations, so the large tasks get a skeleton, if a
     less frugal one;
   * ``wa5`` — lazy weighted A* with w = 5 on h_FF with budget costs: the
     cheapest skeletons where it finishes (a ZenoTravel skeleton at 1.84
     budget units where the greedy ones spend 3.0–3.9);
   * ``gc`` — goal count: with cost tie-breaking, a uniform-cost search from
     one goal reached to the next (on routing tasks, nearest goal first;
     ``ser`` now answers those first).

   The configurations run one after the other in this order: the agents'
   (where there are agents), then ``ser`` and ``ser2`` (on the large tasks only they find a skeleton), then
   ``lac``, ``ff2``, ``wa2``, ``la``, ``wa5`` and ``gc``, each with a share
   of the time left and the plain costs. ``gc`` comes last with a tenth:
   on ZenoTravel it never found a skeleton, and its 1.4–1.8 s of the
   round (a fifth of the time left, third in the order) were time the
   perturbed rounds below need.

   Then the same again with each budget's weight in the costs changed,
   until the time is up: which budget binds is not known in advance, and
   another weighting gives another skeleton. Odd rounds draw each weight's
   factor in [1/2, 2] from a generator seeded with the round number (so runs
   repeat); even rounds move the weights toward the budgets the last
   skeleton that did not allocate overspent (each scaled by its share of
   that skeleton's spending over the mean share, within [1/2, 2]).

   From the second round on, each operator's cost is also multiplied by a
   factor drawn per achiever group in [:data:`NOISE_LOW`,
   :data:`NOISE_HIGH`] (seeded by the round, :func:`_noise`): the budget
   weights alone hardly move a route (on ZenoTravel n8 the same 7-flight
   route for every weighting of time against fuel), perturbed distances
   do, and some of the routes found spend less than the unperturbed one
   (wa2 on ZenoTravel n8 s0: 5 of 12 perturbed skeletons allocate, the
   unperturbed one does not). g stays what the steps really spend. A later
   round runs only the configurations that found a skeleton in an earlier
   one (all of them while none has) and have not yet returned a skeleton
   found before (greedy h_FF on ZenoTravel returns the same route however
   the costs are perturbed; once every one of them has, all of them again),
   each for :data:`RERUN_FACTOR` times its longest search so far (at
   least :data:`RERUN_MIN_S`): a configuration that timed out with its share
   in the first round times out again, and one that answers in 0.2 s should
   not hold the time that ten more perturbed searches could use. The
   configuration whose skeletons came closest to the budgets (the least
   greatest fraction of a budget spent) runs first.

2. **Elimination.** Steps the skeleton goal does not need are dropped
   (:func:`flexrr.plan.improve.eliminate`), which spends less of every budget.
3. **Allocation.** ReCon assigns the modalities against the full goal,
   budgets included; its answer is checked by the predictor. A skeleton
   that provably overspends whatever its modalities (:func:`overspent`:
   the least each step can spend, of each budget and of mixes of two)
   is not given to ReCon.
4. **Thinning.** When that fails, costly steps are dropped as long as some
   modalities still reach the goal without its budgets (:func:`thin`), and
   the allocation is tried again after each. Only a skeleton closer to the
   budgets (the least greatest share of a budget spent) than every one
   thinned before is thinned: thinning made 1 of the 108 generated
   problems allocate (rover-hard n35 s0, its first skeleton), and on
   ZenoTravel it took 1.3–2.3 s of a 7 s run (n8 s0, n11 s1, n12 s2),
   mostly ReCon's failed searches for the goal without its budgets (21–28
   of them, 0.02–0.85 s each).

None of this can prove a task unsolvable; :func:`flexrr.plan.planner.plan`
falls back on the complete search for that.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from flexrr.deadline import Deadline
from flexrr.plan.agents import Decomposition, agent_objects, decomposed
from flexrr.plan.costs import Budgets, operator_costs, spending
from flexrr.plan.heuristic import GoalCount, Heuristic, NumericRelaxation, PlanningGoal
from flexrr.plan.improve import eliminate
from flexrr.plan.relaxed import Operator, RelaxedTask, ge_forms
from flexrr.plan.search import (
    SearchOptions,
    SearchResult,
    SearchStatus,
    best_first,
    greedy,
    nodes_left,
    relevant_fluents,
    weighted,
)
from flexrr.plan.serialise import serialised
from flexrr.plan.step import successor
from flexrr.recon.reconfigure import reconfigure
from flexrr.recon.result import Answer
from flexrr.simulate.predict import predict
from flexrr.task import expr as x
from flexrr.task.expr import EffectOp
from flexrr.task.plan import Plan, Step
from flexrr.task.task import Goal, State, Task

#: Skeleton configurations in the order tried in each round, with the share of the remaining time each may use.
CONFIGS: tuple[tuple[str, float], ...] = (
    ("agf", 0.3),
    ("agw", 0.3),
    ("ser", 0.75),
    ("ser2", 0.5),
    ("lac", 0.2),
    ("ff2", 0.35),
    ("wa2", 0.4),
    ("la", 0.3),
    ("wa5", 0.3),
    ("gc", 0.1),
)
#: The weight of h in each weighted configuration (lazy weighted A*).
WEIGHTS = {"wa5": 5.0, "wa2": 2.0}
#: Configurations that reach the goal a few goal atoms at a time (:mod:`flexrr.plan.serialise`): how many.
SERIAL: dict[str, int] = {"ser": 1, "ser2": 2}
#: Configurations that plan each agent's part alone (:mod:`flexrr.plan.agents`), with which search per part;
#: tasks without agents skip them.
AGENTS = {"agf": "ff2", "agw": "wa5"}
#: Where there are agents, their configurations run alone until this share of the time has passed.
AGENT_SHARE = 0.5
#: Configurations whose search looks ahead along the relaxed plan.
LOOKAHEAD = frozenset({"la", "lac"})
#: Rounds of configurations, at most (the first with unit weights, the others perturbed); time ends them first.
ROUNDS = 60
#: The range of the per-group cost factors of the perturbed rounds (:func:`_noise`).
NOISE_LOW = 0.7
NOISE_HIGH = 1.4
#: A later round's search may take this many times the configuration's longest search so far ...
RERUN_FACTOR = 4.0
#: ... and at least this many seconds.
RERUN_MIN_S = 0.25
#: Notes on searches that did not allocate kept in an outcome's detail (the rest are counted).
NOTES = 12
#: Time for one allocation, at most (ReCon answers most skeletons in milliseconds).
ALLOCATION_S = 2.0
#: Steps :func:`thin` tries to drop, at most.
THIN_TRIES = 40
#: The mixes of two budgets :func:`overspent` bounds besides each budget alone (weights on their fractions).
MIXES = (0.25, 0.5, 0.75)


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


def skeleton_dominance(
    relaxed: RelaxedTask, goal: PlanningGoal, key: Sequence[int]
) -> list[tuple[int, float]]:
    """Key fluents with a direction in which more is better: every condition reading them agrees.

    A fluent qualifies when each precondition and goal condition reads it
    with the same sign, and no effect on a key fluent reads it. The
    precondition of an operator that assigns the fluent itself is not
    counted (``refuel`` needs a tank that is not full: it is the remedy for
    too little, not a reason to prefer less).
    """
    keyed = set(key)
    sign: dict[int, float] = {}
    mixed: set[int] = set()

    def note(expr: object, negate: bool = False) -> None:
        if not isinstance(expr, x.Linear):
            mixed.update(f for f in expr.fluents() if f in keyed)  # type: ignore[attr-defined]
            return
        for f, c in expr.terms:
            if f not in keyed:
                continue
            d = 1.0 if (c > 0) != negate else -1.0
            if sign.setdefault(f, d) != d:
                mixed.add(f)

    for f in goal.forms:
        note(relaxed.forms[f][0])
    for op in relaxed.operators:
        assigned = {e.target for e in op.modality.effects if e.op == EffectOp.ASSIGN}
        for f in op.pre_conds:
            expr = relaxed.forms[f][0]
            if not (expr.fluents() & assigned):
                note(expr)
        for e in op.modality.effects:
            if e.target in keyed:
                read = (
                    e.expr.fluents() - {e.target}
                    if e.op in (EffectOp.INCREASE, EffectOp.DECREASE)
                    else e.expr.fluents()
                )
                mixed.update(read & keyed)
                if e.op not in (EffectOp.INCREASE, EffectOp.DECREASE, EffectOp.ASSIGN):
                    mixed.add(e.target)
    return [(f, d) for f, d in sorted(sign.items()) if f not in mixed]


def _heuristics(
    name: str, relaxed: RelaxedTask, goal: PlanningGoal, costs: Sequence[float]
) -> list[Heuristic]:
    if name in AGENTS:
        return _heuristics(AGENTS[name], relaxed, goal, costs)
    if name == "gc":
        return [GoalCount(relaxed, goal)]
    if name in ("ff2", "la"):  # unit costs and budget costs, alternating
        return [NumericRelaxation(relaxed, goal, "hff"), NumericRelaxation(relaxed, goal, "hff", costs=costs)]
    if name == "lac" or name in WEIGHTS or name in SERIAL:
        return [NumericRelaxation(relaxed, goal, "hff", costs=costs)]
    raise ValueError(f"unknown skeleton configuration {name!r}")


def allocate(task: Task, goal: Goal, state: State, steps: Plan, deadline: Deadline) -> Plan | None:
    """The skeleton ``steps`` with modalities that reach ``goal`` from ``state``, or None (ReCon, step 0)."""
    target = task if goal is task.goal else replace(task, goal=goal)
    if not steps:
        return steps if predict(target, steps, state).valid else None
    result = reconfigure(target, steps, 0, state, backend="auto", timeout_s=deadline, minimal_change=False)
    if result.status in (Answer.ALREADY_VALID, Answer.RECONFIGURED) and result.plan is not None:
        return result.plan
    return None


@dataclass(frozen=True, slots=True)
class Budgeted:
    """A task whose goal has budgets, as plan-then-allocate sees it: ``target`` is ``goal`` relaxed."""

    task: Task
    relaxed: RelaxedTask
    start: State
    goal: Goal
    target: PlanningGoal
    spend: Budgets


def plan_then_allocate(
    problem: Budgeted,
    deadline: Deadline,
    progress: Callable[[int, float], None] | None = None,
    configs: Sequence[tuple[str, float]] = CONFIGS,
    rounds: int = ROUNDS,
    max_nodes: int | None = None,
) -> Outcome:
    """Try each skeleton configuration until one allocates (module docstring); ``max_nodes``: all searches."""
    if deadline.left() <= 0.05:
        return Outcome(None, 0, 0, 0, "no time left for a skeleton")
    run = _Allocator(problem, deadline, progress, max_nodes)
    if run.decomposition is None:
        configs = [c for c in configs if c[0] not in AGENTS]
    weights: list[float] | None = None
    perturbed = 0  # the rounds with perturbed costs so far
    for _ in range(rounds):
        chosen = run.schedule(configs)
        if not run.ran.isdisjoint(name for name, _ in chosen):
            # odd rounds: seeded random weights; even rounds: moved toward what the last skeleton overspent
            perturbed += 1
            usage = run.usage
            weights = (
                _reweighted(weights, usage)
                if usage and perturbed % 2 == 0
                else _weights(perturbed, len(problem.spend.forms))
            )
            run.usage = None
            outcome = run.round(perturbed, weights, chosen)
        else:  # every configuration's first search has the plain costs
            outcome = run.round(0, None, chosen)
        if outcome is not None:
            return outcome
    return run.outcome(None, run.summary())


class _Allocator:
    """The rounds of plan-then-allocate: the skeleton goal, the work done, the notes, the last usage."""

    def __init__(
        self,
        problem: Budgeted,
        deadline: Deadline,
        progress: Callable[[int, float], None] | None,
        max_nodes: int | None,
    ) -> None:
        self.problem = problem
        self.deadline = deadline
        self.progress = progress
        self.max_nodes = max_nodes
        relaxed, spend = problem.relaxed, problem.spend
        self.skeleton = skeleton_goal(relaxed, problem.target, spend)
        skeleton = self.skeleton
        self.loose = Goal(frozenset(skeleton.atoms), frozenset(skeleton.neg_atoms), skeleton.conditions)
        self.key = skeleton_key(relaxed, skeleton, spend)
        self.dominance = skeleton_dominance(relaxed, skeleton, self.key)
        self.expanded = self.generated = self.evaluated = 0
        self.notes: list[str] = []
        self.usage: list[float] | None = (
            None  # what the last skeleton that did not allocate spent of each budget
        )
        self.took: dict[str, float] = {}  # per configuration that found a skeleton: its longest search (s)
        self.seen: set[tuple[int, ...]] = set()  # the skeletons found so far, as operator indices
        self.stale: set[str] = set()  # configurations that found a skeleton found before
        self.closest: dict[str, float] = {}  # per configuration: the least overspending of its skeletons
        self.ran: set[str] = set()  # the configurations that have searched at least once
        self.thinned = math.inf  # the least greatest share of a budget spent by a skeleton thinned so far
        self.agents_until = deadline.clock() + AGENT_SHARE * deadline.left()
        agents = agent_objects(problem.task)
        self.decomposition = (
            Decomposition(
                relaxed, problem.start, skeleton, operator_costs(relaxed, spend, problem.start.values), agents
            )
            if agents
            else None
        )

    def summary(self) -> str:
        """The notes of the searches that did not allocate: the first :data:`NOTES` of them, then a count."""
        shown = "; ".join(self.notes[:NOTES])
        more = len(self.notes) - NOTES
        return f"{shown}; {more} more searches, none allocated" if more > 0 else shown

    def outcome(self, plan: Plan | None, detail: str) -> Outcome:
        return Outcome(plan, self.expanded, self.generated, self.evaluated, detail)

    def round(
        self, round_: int, weights: list[float] | None, configs: Sequence[tuple[str, float]]
    ) -> Outcome | None:
        """Each configuration with these weights: an outcome to return (a plan, or out of budget), else None."""
        problem = self.problem
        costs = operator_costs(problem.relaxed, problem.spend, problem.start.values, weights=weights)
        if round_ > 0:
            costs = _noise(problem.relaxed, costs, round_)
        spent = spending(problem.relaxed, problem.spend, weights=weights)
        for name, share in configs:
            left = self.deadline.left()
            if left <= 0.05 or (self.max_nodes is not None and self.expanded >= self.max_nodes):
                return self.outcome(None, self.summary())
            t0 = self.deadline.clock()
            budget = self.deadline.within(self.allowed(name, left * share))
            found = self.search(name, costs, spent, budget, round_)
            took = self.deadline.clock() - t0
            self.ran.add(name)
            if found.status is SearchStatus.SOLVED:
                self.took[name] = max(self.took.get(name, 0.0), took)
                route = tuple(op.index for op in found.operators)
                if route in self.seen:
                    self.stale.add(name)
                self.seen.add(route)
            self.expanded += found.expanded
            self.generated += found.generated
            self.evaluated += found.evaluated
            allocated = self.allocated(found, f"{name}/{round_}", costs)
            if allocated is not None:
                return allocated
        return None

    def search(
        self,
        name: str,
        costs: list[float],
        spent: Callable[[State, State, int], float],
        deadline: Deadline,
        round_: int = 0,
    ) -> SearchResult:
        """One skeleton search of configuration ``name`` with these operator costs and step costs."""
        problem = self.problem
        inner = AGENTS.get(name, name)
        options = SearchOptions(
            key=weighted(WEIGHTS[inner]) if inner in WEIGHTS else greedy,
            lazy=True,
            preferred=True,
            max_nodes=nodes_left(self.max_nodes, self.expanded),
            progress=self.progress,
            costs=costs,
            key_fluents=self.key,
            dominance=self.dominance,
            lookahead=name in LOOKAHEAD,
            step_cost=spent,
        )
        if name in AGENTS and self.decomposition is not None:
            return decomposed(
                self.decomposition,
                problem.start,
                round_,
                lambda relaxed, goal, sub_costs: _heuristics(inner, relaxed, goal, sub_costs),
                options,
                costs,
                deadline,
            )
        heuristics = _heuristics(name, problem.relaxed, self.skeleton, costs)
        if name in SERIAL:
            (heuristic,) = heuristics
            assert isinstance(heuristic, NumericRelaxation)
            return serialised(
                problem.relaxed, problem.start, self.skeleton, heuristic, options, deadline, SERIAL[name]
            )
        return best_first(problem.relaxed, problem.start, self.skeleton, heuristics, options, deadline)

    def schedule(self, configs: Sequence[tuple[str, float]]) -> Sequence[tuple[str, float]]:
        """The configurations of the next round (module docstring).

        Where there are agents, their configurations alone until
        :data:`AGENT_SHARE` of the time has passed (or at once, when their
        first searches found no skeleton); then the serial ones alone, then
        every configuration not yet tried; then those that found a skeleton
        (all of them while none has), fresh ones first, closest first.
        """
        agents = [c for c in configs if c[0] in AGENTS]
        tried = all(c[0] in self.ran for c in agents)
        found = any(c[0] in self.took for c in agents)
        if agents and self.deadline.clock() < self.agents_until and (found or not tried):
            return agents
        untried = [c for c in configs if c[0] not in self.ran]
        serial = [c for c in configs if c[0] in SERIAL]
        if any(c in untried for c in serial):
            return [c for c in serial if c in untried]
        if untried or not self.took:
            return untried or configs
        fresh = [(name, share) for name, share in configs if name in self.took and name not in self.stale]
        chosen = fresh or [(name, share) for name, share in configs if name in self.took]
        return sorted(chosen, key=lambda c: self.closest.get(c[0], math.inf))

    def allowed(self, name: str, share_s: float) -> float:
        """Seconds for a search of ``name``: its share at first, later a few times its longest one."""
        took = self.took.get(name)
        if took is None:
            return share_s
        return max(RERUN_MIN_S, RERUN_FACTOR * took)

    def allocated(self, found: SearchResult, tag: str, costs: Sequence[float]) -> Outcome | None:
        """The skeleton ``found`` with modalities allocated (directly, else thinned), or None (noted)."""
        problem = self.problem
        task, start, goal, deadline = problem.task, problem.start, problem.goal, self.deadline
        if found.status is not SearchStatus.SOLVED:
            self.notes.append(f"{tag}: no skeleton ({found.status.value})")
            return None
        candidates = _candidates(found, start, self.skeleton, task.tolerance)
        for label, ops in candidates:
            if deadline.left() <= 0.05:
                break
            if overspent(problem.relaxed, problem.spend, ops, task.tolerance):
                continue
            steps = tuple(Step(op.action, op.modality) for op in ops)
            allocated = allocate(task, goal, start, steps, deadline.within(ALLOCATION_S))
            if allocated is not None:
                detail = f"skeleton ({tag}, {label}, {len(ops)} steps) with modalities allocated by ReCon"
                return self.outcome(allocated, detail)
        self.usage = _usage(problem.relaxed, problem.spend, start, candidates[0][1])
        closest = max(self.usage, default=0.0)
        if closest < self.thinned:
            self.thinned = closest
            thinned = thin(problem, self.loose, candidates[0][1], costs, deadline)
            if thinned is not None:
                detail = (
                    f"skeleton ({tag}, thinned to {len(thinned)} steps) with modalities allocated by ReCon"
                )
                return self.outcome(thinned, detail)
        name = tag.split("/")[0]
        self.closest[name] = min(self.closest.get(name, math.inf), closest)
        self.notes.append(f"{tag}: skeleton of {len(found.operators)} steps, no allocation")
        return None


def thin(
    problem: Budgeted,
    loose: Goal,
    ops: Sequence[Operator],
    costs: Sequence[float],
    deadline: Deadline,
    tries: int = THIN_TRIES,
) -> Plan | None:
    """Drop costly steps while *some* modalities still reach ``loose``; return as soon as ``goal`` allocates.

    Action elimination keeps a step that the skeleton's own modalities need
    (a transmission, with high-resolution pictures filling the memory); with
    other modalities (low resolution) it may be spare, and dropping it may
    be what the budgets need. Each drop (of the step and the later steps
    that are then inapplicable, the goal atoms still reached) is kept when
    ReCon finds modalities reaching the goal without its budgets; the full
    goal is tried after each drop kept. Costliest steps are tried first,
    ``tries`` of them at most.
    """
    task, start, goal = problem.task, problem.start, problem.goal
    plan = list(ops)
    ranked = sorted(range(len(plan)), key=lambda k: (-costs[plan[k].index], k))
    order = list(dict.fromkeys(plan[k] for k in ranked))[:tries]
    for victim in order:
        if deadline.left() < 0.05:
            return None
        if victim not in plan:
            continue
        shorter = _drop(plan, plan.index(victim), start, loose)
        if shorter is None:
            continue
        steps = tuple(Step(op.action, op.modality) for op in shorter)
        if allocate(task, loose, start, steps, deadline.within(ALLOCATION_S)) is None:
            continue
        plan = shorter
        if overspent(problem.relaxed, problem.spend, shorter, task.tolerance):
            continue
        allocated = allocate(task, goal, start, steps, deadline.within(ALLOCATION_S))
        if allocated is not None:
            return allocated
    return None


def overspent(relaxed: RelaxedTask, spend: Budgets, ops: Sequence[Operator], tol: float) -> bool:
    """Whether no modalities of the steps ``ops`` can keep within the budgets (a proof, or False).

    When every modality of each step changes the fluents of the budgets by
    constants, a step spends at least the least any of its modalities
    spends, of each budget, and of each weighted mix of two budgets
    (:data:`MIXES`, on their fractions: a Lagrangian bound, which sees
    that a flight can save time only by burning fuel). If that sum exceeds
    the mix of the slacks, ReCon cannot allocate the skeleton, and need not
    try (ZenoTravel n8 s0: 11 of the 13 skeletons of a 7 s run, each
    a failed ReCon search otherwise). Steps with state-dependent
    effects on a budget's fluents: no proof.
    """
    spent = _least_spending(relaxed, spend, ops)
    if spent is None:
        return False
    count = len(spend.forms)
    scale = [1.0 / max(abs(s), 1.0) for s in spend.slack]
    mixes = [{b: 1.0} for b in range(count)]
    mixes += [{b: t, c: 1.0 - t} for b in range(count) for c in range(b + 1, count) for t in MIXES]
    for mix in mixes:
        least = sum(min(sum(w * scale[b] * row[b] for b, w in mix.items()) for row in step) for step in spent)
        allowed = sum(w * scale[b] * (spend.slack[b] + tol) for b, w in mix.items())
        if least > allowed + 1e-9:
            return True
    return False


def _least_spending(
    relaxed: RelaxedTask, spend: Budgets, ops: Sequence[Operator]
) -> list[list[list[float]]] | None:
    """Per step, per modality of its action: what it spends of each budget; None unless all are constants."""
    exprs = [relaxed.forms[f][0] for f in spend.forms]
    if not all(isinstance(e, x.Linear) for e in exprs):
        return None
    read = set().union(*(e.fluents() for e in exprs))
    coefs = [dict(e.terms) for e in exprs if isinstance(e, x.Linear)]
    out: list[list[list[float]]] = []
    for op in ops:
        rows: list[list[float]] = []
        for alt in relaxed.modalities_of[id(op.action)]:
            if read.intersection(alt.complex_targets):
                return None
            rows.append([-sum(c.get(f, 0.0) * k for f, k in alt.increments) for c in coefs])
        out.append(rows)
    return out


def _drop(plan: Sequence[Operator], i: int, start: State, goal: Goal) -> list[Operator] | None:
    """``plan`` without step i and the later steps then propositionally inapplicable, if the goal atoms hold."""
    atoms = set(start.atoms)
    kept: list[Operator] = []
    for k, op in enumerate(plan):
        action = op.action
        if k == i or not action.pre_pos <= atoms or not atoms.isdisjoint(action.pre_neg):
            if k < i:
                return None  # the plan was not propositionally valid: leave it
            continue
        atoms.difference_update(action.delete)
        atoms.update(action.add)
        kept.append(op)
    if not goal.pos <= atoms or not atoms.isdisjoint(goal.neg):
        return None
    return kept


def _usage(relaxed: RelaxedTask, spend: Budgets, start: State, ops: Sequence[Operator]) -> list[float]:
    """The fraction of each budget ``ops`` spend from ``start`` in their own modalities."""
    state = start
    for op in ops:
        state = successor(state, op)
    out = []
    for f, slack in zip(spend.forms, spend.slack, strict=True):
        expr = relaxed.forms[f][0]
        spent = expr.evaluate(start.values) - expr.evaluate(state.values)
        out.append(spent / slack if slack > 1e-9 and spent == spent else 1.0)
    return out


def _reweighted(weights: Sequence[float] | None, usage: Sequence[float]) -> list[float]:
    """Weights moved toward the budgets a skeleton overspent: each scaled by its usage over the mean, in [1/2, 2]."""
    base = [1.0] * len(usage) if weights is None else list(weights)
    mean = sum(usage) / len(usage) if usage else 1.0
    if mean <= 0:
        return base
    return [w * max(0.5, min(2.0, u / mean)) for w, u in zip(base, usage, strict=True)]


def _weights(round_: int, count: int) -> list[float] | None:
    """Unit weights in round 0; afterwards each weight a factor in [1/2, 2], seeded by the round."""
    if round_ == 0:
        return None
    rng = random.Random(f"flexrr.plan.allocate/{round_}")
    return [math.exp(rng.uniform(-math.log(2.0), math.log(2.0))) for _ in range(count)]


def _noise(relaxed: RelaxedTask, costs: Sequence[float], round_: int) -> list[float]:
    """``costs`` each multiplied by a factor in [NOISE_LOW, NOISE_HIGH] drawn per achiever group, seeded by the round.

    One factor per group keeps the costs of operators with the same numeric
    effects equal, as the relaxation's achiever groups require.
    """
    rng = random.Random(f"flexrr.plan.allocate/noise/{round_}")
    factor: dict[int, float] = {}
    out: list[float] = []
    for op in relaxed.operators:
        group = relaxed.group_of[op.index]
        if group not in factor:
            factor[group] = rng.uniform(NOISE_LOW, NOISE_HIGH)
        out.append(costs[op.index] * factor[group])
    return out


def _candidates(
    found: SearchResult, start: State, goal: PlanningGoal, tol: float
) -> list[tuple[str, Sequence[Operator]]]:
    """The skeleton after action elimination, then as found (when elimination changed it)."""
    shorter = eliminate(found.operators, start, goal, tol)
    if len(shorter) == len(found.operators):
        return [("as found", found.operators)]
    return [("eliminated", shorter), ("as found", found.operators)]
