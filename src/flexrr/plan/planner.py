"""The built-in planner: plan from any state to any goal, returning MMA steps (Alg. 5's mod_of).

Search runs over operators (ground action × modality), so a plan comes back
with its modalities directly. Configurations: ``gbfs`` (lazy greedy
best-first with helpful actions, the default), ``wastar`` (weighted A*,
w = 2, eager), ``astar`` (w = 1 with h_add, not admissible).

Without budgets (or with nothing to allocate: one modality per action)
``gbfs`` is a portfolio (:data:`PORTFOLIO`, :data:`NUMERIC_PORTFOLIO`) of
searches run in turn within the one time budget, each for its share of the
time left: plain h_FF, and h_FF with consumption repairs whose relaxed plan
is applied with its repetitions as a lookahead successor; for tasks without
deletes first h_FF with the numeric walk as that successor
(:func:`flexrr.plan.lookahead.walk`: the relaxed plan's goal achievers with
their numeric preconditions reached), then an eager search on helpful
successors only (incomplete, never last). An exhausted complete one proves
the goal unreachable. The plan found is then shortened by action
elimination (:func:`flexrr.plan.improve.eliminate`) and by dropping pairs of
steps that cancel (:func:`flexrr.plan.improve.cancel_pairs`) within a
quarter of the time left.

A goal with *budgets* (bounds no step can help, such as ``(< (time) 50)``
or ``(> (power r1) 100)``, see :mod:`flexrr.plan.costs`) makes ``gbfs`` run
in three phases within the one time budget: a short complete search (small
tasks are solved or proved unsolvable at once); plan-then-allocate
(:mod:`flexrr.plan.allocate`: a skeleton that spends little of the budgets,
its modalities chosen by ReCon; where the task has agents, such as
ZenoTravel's aircraft, the skeleton is first searched agent by agent,
:mod:`flexrr.plan.agents`) until 3/4 of the budget; then the complete
search again for the rest. Every plan returned reaches the goal (the search
checks it, ReCon's answers are re-checked by the predictor); ``unsolvable``
comes only from an exhausted complete search. The complete search prunes
with sound numeric dominance (:func:`flexrr.plan.search.sound_dominance`:
with more power and less time, everything else equal, a state is at least
as good) and with budgets already spent (a dead end).

What is optimised: nothing is guaranteed. Without budgets plan length is the
search cost; with budgets the skeleton search breaks ties by the budgets
spent, which is what makes its plans frugal enough to allocate. The
problem's ``:metric`` is not used.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from enum import Enum

from flexrr.deadline import Deadline, OutOfTime, deadline_of
from flexrr.plan.allocate import Budgeted, plan_then_allocate
from flexrr.plan.costs import Budgets, budgets
from flexrr.plan.heuristic import NumericRelaxation, PlanningGoal, planning_goal
from flexrr.plan.improve import cancel_pairs, eliminate
from flexrr.plan.relaxed import RelaxedTask
from flexrr.plan.search import (
    SearchOptions,
    SearchResult,
    SearchStatus,
    best_first,
    greedy,
    nodes_left,
    relevant_fluents,
    sound_dominance,
    weighted,
)
from flexrr.plan.view import View, needs_view, planning_view
from flexrr.simulate.apply import apply
from flexrr.task.plan import Plan, Step
from flexrr.task.task import Goal, State, Task


class PlanStatus(Enum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"


@dataclass(frozen=True, slots=True)
class PlanResult:
    status: PlanStatus
    plan: Plan
    planner: str
    expanded: int = 0
    generated: int = 0
    evaluated: int = 0
    time_s: float = 0.0
    detail: str = ""


#: The built-in searches by name (what each is; the CLI's --search choices).
SEARCHES: dict[str, str] = {
    "gbfs": "lazy greedy best-first with helpful actions (the default)",
    "wastar": "weighted A*, w = 2 with h_ff, eager",
    "astar": "w = 1 with h_add (not admissible), eager",
}
#: With budgets: the first complete search runs for this share of the time budget, at most PROBE_S.
PROBE_SHARE = 0.1
PROBE_S = 1.0
#: ... and plan-then-allocate until this share of the time budget has passed.
ALLOCATE_SHARE = 0.75
#: Action elimination after the portfolio's search may use this share of the time left.
ELIMINATE_SHARE = 0.25
_RELAXED: dict[int, RelaxedTask] = {}
#: A clause round that plans on from the last round's final state gets this share of the time left.
CONTINUE_SHARE = 1 / 3
_VIEWS: dict[tuple[int, int, tuple[int, ...]], View] = {}


def relaxed_task(task: Task, deadline: Deadline | None = None) -> RelaxedTask:
    """The planning view of ``task``, compiled once and cached while the task lives."""
    cached = _RELAXED.get(id(task))
    if cached is None or cached.task is not task:
        cached = RelaxedTask(task, deadline)
        if len(_RELAXED) > 8:
            _RELAXED.clear()
        _RELAXED[id(task)] = cached
    return cached


def _view(task: Task, goal: Goal, active: tuple[int, ...]) -> View:
    """The conjunctive view of ``task`` for ``goal`` with its clauses ``active`` only, cached while both live."""
    key = (id(task), id(goal), active)
    cached = _VIEWS.get(key)
    if cached is None or cached.original is not task or cached.goal_of is not goal:
        sub = replace(goal, clauses=tuple(goal.clauses[i] for i in active))
        cached = replace(planning_view(task, sub), goal_of=goal)
        if len(_VIEWS) > 8:
            _VIEWS.clear()
        _VIEWS[key] = cached
    return cached


def _plan_clauses(
    task: Task,
    state: State | None,
    goal: Goal,
    search: str,
    deadline: Deadline,
    max_nodes: int | None,
    progress: Callable[[int, float], None] | None,
) -> PlanResult:
    """Plan for a goal with clauses, adding clauses as the plans found violate them.

    The first round plans for the goal's conjunctive part only; the clauses the plan's final state
    violates join the goal (as goal actions, :mod:`flexrr.plan.view`) and the next round plans on
    from that final state, the plan so far kept, within :data:`CONTINUE_SHARE` of the time left.
    When a round from such a state finds no plan in that time, the search starts again from
    ``state`` with every clause that joined so far (a relaxation of the
    goal, so ``unsolvable`` there is final). A plan whose final state satisfies every clause is
    returned.
    """
    origin = task.init if state is None else state
    start: State = origin
    prefix: Plan = ()
    active: tuple[int, ...] = ()
    while True:
        view = _view(task, goal, active)
        budget = deadline.share(CONTINUE_SHARE) if prefix else deadline
        try:
            found = _plan(view.task, start, view.goal, search, budget, max_nodes, progress)
        except OutOfTime:
            if budget is deadline or deadline.expired():
                raise
            found = PlanResult(PlanStatus.TIMEOUT, (), f"builtin-{search}")
        steps = (*prefix, *view.back(found.plan))
        if found.status is not PlanStatus.SOLVED and prefix:
            start, prefix = origin, ()  # planning on from a reached state failed: from the start again
            continue
        if found.status is not PlanStatus.SOLVED:
            return replace(found, plan=steps)
        final = origin
        for step in steps:
            final = apply(final, step.action, step.modality, task.tolerance)
        violated = [
            i
            for i, c in enumerate(goal.clauses)
            if i not in active and not c.holds(final.atoms, final.values, task.tolerance)
        ]
        if not violated:
            return replace(found, plan=steps)
        active = tuple(sorted((*active, *violated)))
        start, prefix = final, steps


def plan(
    task: Task,
    state: State | None = None,
    goal: Goal | None = None,
    *,
    search: str = "gbfs",
    timeout_s: float | Deadline = 60.0,
    max_nodes: int | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> PlanResult:
    """Find a plan from ``state`` (default: the initial state) to ``goal`` (default: the task's goal).

    ``timeout_s`` is the budget in seconds from now, or the caller's
    :class:`~flexrr.deadline.Deadline`; it covers the whole call, the
    compilation of the planning view included.
    """
    if search not in SEARCHES:
        raise ValueError(f"unknown search '{search}' (known: {', '.join(SEARCHES)})")
    deadline = deadline_of(timeout_s)
    t0 = time.perf_counter()
    try:
        return _plan(task, state, goal, search, deadline, max_nodes, progress)
    except OutOfTime:
        return PlanResult(PlanStatus.TIMEOUT, (), f"builtin-{search}", time_s=time.perf_counter() - t0)


def _plan(
    task: Task,
    state: State | None,
    goal: Goal | None,
    search: str,
    deadline: Deadline,
    max_nodes: int | None,
    progress: Callable[[int, float], None] | None,
) -> PlanResult:
    wanted = task.goal if goal is None else goal
    if wanted.blocked:
        return PlanResult(
            PlanStatus.UNSOLVABLE, (), "builtin", detail=f"goal cannot hold: {wanted.blocked[0]}"
        )
    if needs_view(task, wanted):  # disjunctions: plan on conjunctive views, map the plan back
        return _plan_clauses(task, state, wanted, search, deadline, max_nodes, progress)
    deadline.check()
    relaxed = relaxed_task(task, deadline)
    start = task.init if state is None else state
    target = planning_goal(relaxed, wanted)
    if search == "gbfs":
        spend = budgets(relaxed, target, start.values, deadline)
        deadline.check()
        dominance = sound_dominance(relaxed, target, relevant_fluents(relaxed, target), deadline)
        deadline.check()
        complete = _Complete(relaxed, target, dominance, progress, deadline)
        # nothing to allocate with one modality per action; ReCon cannot allocate with conditional effects
        multimodal = any(len(a.modalities) > 1 for a in task.actions)
        if spend and multimodal and not any(a.conditional for a in task.actions):
            return _budgeted(task, complete, start, wanted, spend, deadline, max_nodes)
        found = complete.search(start, deadline, max_nodes, portfolio(relaxed))
        return _result(_shortened(found, start, target, task.tolerance, deadline), search)
    weight, kind = (2.0, "hff") if search == "wastar" else (1.0, "hadd")
    result = best_first(
        relaxed,
        start,
        target,
        NumericRelaxation(relaxed, target, kind),
        SearchOptions(
            key=weighted(weight), lazy=False, preferred=False, max_nodes=max_nodes, progress=progress
        ),
        deadline,
    )
    return _result(result, search)


@dataclass(frozen=True, slots=True)
class Config:
    """One search of the portfolio: lazy GBFS with helpful actions on this heuristic (complete), or with
    ``pruned`` eager GBFS on the helpful successors only (incomplete: never last).

    ``share``: the part of the time left it may use (the last one uses all of it).
    """

    heuristic: str
    consumption: bool
    share: float
    lookahead: bool = False  # the relaxed plan applied as far as it goes, repetitions included
    walk: bool = False  # the relaxed plan's goal achievers applied, their preconditions reached
    # eager, only helpful successors, every applicable raiser of a failing numeric condition helpful, and
    # a second open list whose ties go to the deeper state
    pruned: bool = False


#: The default search's portfolio (without budgets, or without modalities to allocate), measured on
#: IPC-2023 numeric p01-p04 and IPC-2002 p11-p20 (10-20 s a problem, under load): plain h_FF first, for
#: most of the time (the best alone on IPC-2002: zenotravel p15/p16 and driverlog p12 need 6-8 s of 10);
#: then h_FF with consumption repairs and the relaxed plan applied with its repetitions (YAHSP's lookahead),
#: which solves the purely numeric tasks plain h_FF does not (ext-plant-watering, pathwaysmetric p04) in a
#: few hundred expansions.
#: The complete search of the budgeted phases (see the module docstring).
PLAIN = Config("hff", False, 1.0)
PORTFOLIO: tuple[Config, ...] = (
    Config("hff", False, 0.55),
    Config("hff", True, 1.0, lookahead=True),
)


#: For tasks whose operators delete no atom (counters, farmland, ext-plant-watering, sailing, drone,
#: block-grouping: the propositional part of the relaxation is exact, the numeric part is the problem),
#: measured on IPC-2023 numeric (40 s a configuration, load 4-6 on 2 cores):
#:
#: 1. the numeric walk (:func:`flexrr.plan.lookahead.walk`): ext-plant-watering, farmland, sailing and
#:    fo-sailing p01-p20 in 1-7 expansions and at most 0.9 s (where the lookahead needs ~10,000 expansions
#:    for ext-plant-watering p03); a twentieth of the time, since it answers at once or not at all;
#: 2. eager greedy search on helpful successors only, every applicable operator that raises a failing
#:    numeric condition helpful, ties broken first-in-first-out and toward the deeper state in turn
#:    (ENHSP's ``sat-hmrph`` setting, with more helpful operators and the second tie-break): counters
#:    p09-p14, p16, p17, p19 in 4-22 s, where the other configurations solve none of p09-p20 in 60 s,
#:    and first-in-first-out alone needs 30 s for p09 and does not solve p13, p14 or p19 in 40 (it solves
#:    p18, in 32 s, which this does not);
#: 3. the lookahead (drone p10 in 0.9 s, where plain h_FF needs 5.7);
#: 4. plain h_FF (fo-counters p11: 8 s, 5,354 expansions, where the lookahead finds nothing in 40 s).
NUMERIC_PORTFOLIO: tuple[Config, ...] = (
    Config("hff", True, 0.05, walk=True),
    Config("hff", False, 0.5, pruned=True),
    Config("hff", True, 0.4, lookahead=True),
    Config("hff", False, 1.0),
)


def portfolio(relaxed: RelaxedTask) -> tuple[Config, ...]:
    """The default search's configurations for this task: :data:`NUMERIC_PORTFOLIO` or :data:`PORTFOLIO`."""
    if all(not op.action.delete for op in relaxed.operators):
        return NUMERIC_PORTFOLIO
    return PORTFOLIO


@dataclass(frozen=True, slots=True)
class _Complete:
    """The greedy searches of a portfolio (lazy GBFS on h_FF with helpful actions, or the pruned eager one),
    with sound numeric dominance."""

    relaxed: RelaxedTask
    target: PlanningGoal
    dominance: list[tuple[int, float]]
    progress: Callable[[int, float], None] | None
    # the call's whole budget, checked while a heuristic is set up (a stage's own deadline only ends the stage)
    budget: Deadline

    def search(
        self,
        start: State,
        deadline: Deadline,
        max_nodes: int | None,
        configs: Sequence[Config] = (PLAIN,),
    ) -> SearchResult:
        """The ``configs`` in turn, each until its share of the time left; the first answer stands.

        An exhausted complete one proves the goal unreachable (a pruned one
        that runs out of states ends as a timeout: the next one runs); the
        last runs until the deadline.
        """
        expanded = generated = evaluated = 0
        t0 = time.perf_counter()
        result = SearchResult(SearchStatus.TIMEOUT, (), 0, 0, 0, 0.0, math.inf)
        for k, config in enumerate(configs):
            if deadline.expired():
                break
            last = k == len(configs) - 1
            part = deadline if last else deadline.share(config.share)
            result = self._one(start, part, nodes_left(max_nodes, expanded), config)
            expanded += result.expanded
            generated += result.generated
            evaluated += result.evaluated
            if result.status is not SearchStatus.TIMEOUT:
                break
        return SearchResult(
            result.status,
            result.operators,
            expanded,
            generated,
            evaluated,
            time.perf_counter() - t0,
            result.h_init,
        )

    def _one(self, start: State, deadline: Deadline, max_nodes: int | None, config: Config) -> SearchResult:
        if deadline.expired():
            return SearchResult(SearchStatus.TIMEOUT, (), 0, 0, 0, 0.0, math.inf)
        return best_first(
            self.relaxed,
            start,
            self.target,
            [
                NumericRelaxation(
                    self.relaxed,
                    self.target,
                    config.heuristic,
                    consumption=config.consumption,
                    deadline=self.budget,
                    numeric_helpful=config.pruned,
                )
            ],
            SearchOptions(
                key=greedy,
                lazy=not config.pruned,
                preferred=True,
                prune=config.pruned,
                deep_ties=config.pruned,
                max_nodes=max_nodes,
                progress=self.progress,
                dominance=self.dominance,
                lookahead=config.lookahead,
                repeat_lookahead=config.lookahead,
                walk=config.walk,
            ),
            deadline,
        )


def _budgeted(
    task: Task,
    complete: _Complete,
    start: State,
    goal: Goal,
    spend: Budgets,
    deadline: Deadline,
    max_nodes: int | None,
) -> PlanResult:
    """Complete search (short), plan-then-allocate, complete search (the rest): see the module's docstring."""
    t0 = time.perf_counter()
    probe_s = min(PROBE_S, PROBE_SHARE * deadline.left())
    probe = complete.search(start, deadline.within(probe_s), max_nodes)
    if probe.status is not SearchStatus.TIMEOUT:
        return _result(probe, "gbfs")
    deadline.check()
    outcome = plan_then_allocate(
        Budgeted(task, complete.relaxed, start, goal, complete.target, spend),
        deadline.share(ALLOCATE_SHARE),
        complete.progress,
        max_nodes=nodes_left(max_nodes, probe.expanded),
    )
    deadline.check()
    work = (
        probe.expanded + outcome.expanded,
        probe.generated + outcome.generated,
        probe.evaluated + outcome.evaluated,
    )
    if outcome.plan is not None:
        return PlanResult(
            PlanStatus.SOLVED, outcome.plan, "builtin-gbfs", *work, time.perf_counter() - t0, outcome.detail
        )
    left = nodes_left(max_nodes, probe.expanded + outcome.expanded)
    rest = complete.search(start, deadline, left)
    result = _result(rest, "gbfs")
    return PlanResult(
        result.status,
        result.plan,
        result.planner,
        work[0] + rest.expanded,
        work[1] + rest.generated,
        work[2] + rest.evaluated,
        time.perf_counter() - t0,
        outcome.detail,
    )


def _shortened(
    found: SearchResult, start: State, target: PlanningGoal, tol: float, deadline: Deadline
) -> SearchResult:
    """A solved search's plan after action elimination and the pairs of steps that cancel, within
    :data:`ELIMINATE_SHARE` of the time left."""
    if found.status is not SearchStatus.SOLVED or not found.operators:
        return found
    budget = deadline.share(ELIMINATE_SHARE)
    shorter = cancel_pairs(eliminate(found.operators, start, target, tol, budget), start, tol, budget)
    return replace(found, operators=tuple(shorter))


def _result(result: SearchResult, search: str) -> PlanResult:
    status = {
        SearchStatus.SOLVED: PlanStatus.SOLVED,
        SearchStatus.UNSOLVABLE: PlanStatus.UNSOLVABLE,
        SearchStatus.TIMEOUT: PlanStatus.TIMEOUT,
    }[result.status]
    steps = tuple(Step(op.action, op.modality) for op in result.operators)
    return PlanResult(
        status, steps, f"builtin-{search}", result.expanded, result.generated, result.evaluated, result.time_s
    )
