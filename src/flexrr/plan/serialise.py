"""Goal serialisation: a skeleton reached a goal atom (or a few) at a time, the nearest first.

Greedy search for a whole transport goal at once wanders: on the generated
DriverLog n15 s0 problem h_FF with budget costs (``ff2``) needs 730
expansions (13.8 s) for a skeleton of 86 steps whose every drive at its
most frugal modality still burns 1.42 fuel budgets; from n20 on no
configuration finds a skeleton within 10 s. Serialising the goal, as the
generator's own plans are built (the nearest place to deliver or collect
next), takes 97 expansions (0.35 s) on n15 s0 for a skeleton of 70 steps
at 0.78 of the fuel budget (the generator's plan: 0.92), and 213
expansions on n30.

From the current state, the goal atom not yet true that h_add on the
heuristic's costs puts nearest is searched for, together with the goal
atoms already true (so a later stage keeps them); each such search is short,
and each of its evaluations stops as soon as that small goal is reached.
With a ``width`` of k, the k nearest at once: a truck then collects a
second package on its way to the first one's destination (DriverLog n20 s0:
77 steps at 0.81 of the fuel budget with every drive at its most frugal,
which ReCon allocates; one at a time, 91 steps at 0.86 that it does not).
When every goal atom holds, the whole goal (negative atoms, numeric
conditions) is searched for from the state reached, if it does not hold
yet.

Not complete, and no proof of anything: a stage that reaches a dead end or
runs out of time ends the serialisation without a skeleton (the caller has
other configurations, and :func:`flexrr.plan.planner.plan` its complete
search).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

from flexrr.deadline import Deadline
from flexrr.plan.heuristic import NumericRelaxation, PlanningGoal
from flexrr.plan.relaxed import Operator, RelaxedTask
from flexrr.plan.search import SearchOptions, SearchResult, SearchStatus, best_first, is_goal, nodes_left
from flexrr.plan.step import successor
from flexrr.task.task import State


def nearest_atoms(heuristic: NumericRelaxation, state: State, count: int = 1) -> tuple[int, ...]:
    """The ``count`` goal atoms false in ``state`` with the least h_add costs from it (ties: lowest id).

    One exploration that stops once it has reached that many (a full one
    takes 40 ms on DriverLog n30). Fewer when fewer are false or can be
    reached; none when every goal atom holds.
    """
    pending = tuple(a for a in heuristic.goal.atoms if a not in state.atoms)
    if not pending:
        return ()
    cost = heuristic.for_goal(PlanningGoal(pending, (), (), ())).explore(state, first=count).atom_cost
    return tuple(sorted((a for a in pending if cost[a] < math.inf), key=lambda a: (cost[a], a))[:count])


def serialised(
    relaxed: RelaxedTask,
    start: State,
    goal: PlanningGoal,
    heuristic: NumericRelaxation,
    options: SearchOptions,
    deadline: Deadline,
    width: int = 1,
) -> SearchResult:
    """Search for ``goal`` ``width`` goal atoms at a time, nearest first (module docstring).

    ``heuristic`` is the heuristic for the whole ``goal``; each stage uses
    it for its own goal (:meth:`NumericRelaxation.for_goal`). ``options``
    hold for every stage; ``max_nodes`` bounds their expansions together.
    ``UNSOLVABLE`` means only that this serialisation reached a dead end.
    """
    t0 = time.perf_counter()
    state, route = start, list[Operator]()
    work = SearchResult(SearchStatus.SOLVED, (), 0, 0, 0, 0.0, math.inf)  # the stages' counts so far

    def result(status: SearchStatus, operators: tuple[Operator, ...] = ()) -> SearchResult:
        return replace(work, status=status, operators=operators, time_s=time.perf_counter() - t0)

    while True:
        nearest = nearest_atoms(heuristic, state, width)
        if nearest:
            kept = [a for a in goal.atoms if a in state.atoms]
            stage = PlanningGoal(tuple(sorted({*kept, *nearest})), (), (), ())
        elif all(a in state.atoms for a in goal.atoms):
            if is_goal(goal, state, relaxed.task.tolerance):
                return result(SearchStatus.SOLVED, tuple(route))
            stage = goal
        else:
            return result(SearchStatus.UNSOLVABLE)
        found = best_first(
            relaxed,
            state,
            stage,
            heuristic.for_goal(stage),
            replace(options, max_nodes=nodes_left(options.max_nodes, work.expanded)),
            deadline,
        )
        work = replace(
            work,
            expanded=work.expanded + found.expanded,
            generated=work.generated + found.generated,
            evaluated=work.evaluated + found.evaluated,
            h_init=work.h_init if route else found.h_init,
        )
        if found.status is not SearchStatus.SOLVED or not found.operators:
            return result(SearchStatus.UNSOLVABLE if found.status is SearchStatus.SOLVED else found.status)
        for op in found.operators:
            state = successor(state, op, relaxed.task.tolerance)
        route.extend(found.operators)
