"""Best-first search over operators: greedy best-first, weighted A* and A* as one function.

The three differ only in the priority key (pyperplan's ``search/a_star.py``
idea): ``h`` for greedy best-first, ``g + w·h`` for weighted A*. Greedy search
evaluates lazily (a state's heuristic is computed when it is expanded, its
children queued with the parent's value) and keeps a second open list of
successors reached by helpful operators, alternating between the two, as
Fast Downward's lazy greedy search with preferred operators does. States are
hashed (atoms, values) for duplicate detection. A goal condition that can
only get worse (an upper bound on time) prunes a state once violated.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from enum import Enum

from flexrr.plan.heuristic import Heuristic, PlanningGoal, form_need
from flexrr.plan.relaxed import Operator, RelaxedTask
from flexrr.task.expr import apply_effects
from flexrr.task.task import State


class SearchStatus(Enum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"


@dataclass(frozen=True, slots=True)
class SearchResult:
    status: SearchStatus
    operators: tuple[Operator, ...]
    expanded: int
    generated: int
    evaluated: int
    time_s: float
    h_init: float


Key = Callable[[float, float], float]  # (g, h) -> priority


def greedy(g: float, h: float) -> float:
    return h


def weighted(w: float) -> Key:
    def key(g: float, h: float) -> float:
        return g + w * h

    return key


def applicable(relaxed: RelaxedTask, state: State) -> Iterator[Operator]:
    """The operators applicable in ``state`` (propositional and numeric preconditions)."""
    atoms = state.atoms
    values = state.values
    tol = relaxed.task.tolerance
    candidates: list[Operator] = list(relaxed.no_atom_pre)
    for a in atoms:
        bucket = relaxed.by_atom.get(a)
        if bucket:
            candidates.extend(bucket)
    for op in candidates:
        action = op.action
        if not action.pre_pos <= atoms or action.pre_neg & atoms:
            continue
        ok = True
        for cond in op.modality.preconditions:
            if not cond.holds(values, tol):
                ok = False
                break
        if not ok:
            continue
        if op.modality.effects and any(math.isnan(e.expr.evaluate(values)) for e in op.modality.effects):
            continue
        yield op


def successor(state: State, op: Operator) -> State:
    atoms = (state.atoms - op.action.delete) | op.action.add
    if not op.modality.effects:
        return State(atoms, state.values)
    return State(atoms, tuple(apply_effects(state.values, op.modality.effects)))


def is_goal(goal: PlanningGoal, state: State, tol: float) -> bool:
    atoms = state.atoms
    if any(a not in atoms for a in goal.atoms) or any(a in atoms for a in goal.neg_atoms):
        return False
    return all(c.holds(state.values, tol) for c in goal.conditions)


class _Budget(Exception):
    pass


def best_first(
    relaxed: RelaxedTask,
    start: State,
    goal: PlanningGoal,
    heuristic: Heuristic,
    *,
    key: Key = greedy,
    lazy: bool = True,
    preferred: bool = True,
    timeout_s: float = 60.0,
    max_nodes: int | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> SearchResult:
    """Search from ``start`` to ``goal``; ``key`` orders the open list (greedy: h, weighted A*: g + w·h)."""
    t0 = time.perf_counter()
    deadline = t0 + timeout_s
    tol = relaxed.task.tolerance
    dead_forms = [f for f in goal.forms if relaxed.can_only_decrease(f)]

    def doomed(state: State) -> bool:
        return any(form_need(relaxed.forms[f], state.values, tol) > 0 for f in dead_forms)

    parents: dict[State, tuple[State | None, Operator | None, float]] = {}
    closed: set[State] = set()
    open_lists: list[list[tuple[float, int, float, State]]] = [[], []]  # regular, preferred
    counter = 0
    expanded = generated = evaluated = 0
    first = heuristic(start)
    evaluated += 1
    h_init = first.h
    parents[start] = (None, None, 0.0)
    if first.h == math.inf or doomed(start):
        return SearchResult(SearchStatus.UNSOLVABLE, (), 0, 0, 1, time.perf_counter() - t0, h_init)
    heapq.heappush(open_lists[0], (key(0.0, first.h), counter, 0.0, start))
    cached = {start: first}
    turn = 0
    priority_boost = 0
    best_h = first.h

    def extract(state: State) -> tuple[Operator, ...]:
        ops: list[Operator] = []
        current: State | None = state
        while current is not None:
            parent, op, _ = parents[current]
            if op is not None:
                ops.append(op)
            current = parent
        return tuple(reversed(ops))

    try:
        while open_lists[0] or open_lists[1]:
            if max_nodes is not None and expanded >= max_nodes:
                raise _Budget
            if (expanded & 63) == 0 and time.perf_counter() > deadline:
                raise _Budget
            # alternate between the lists, favouring the preferred one after progress
            if priority_boost > 0 and open_lists[1]:
                which = 1
                priority_boost -= 1
            else:
                which = turn if open_lists[turn] else 1 - turn
                turn = 1 - turn
            _, _, g, state = heapq.heappop(open_lists[which])
            if state in closed:
                continue
            closed.add(state)
            evaluation = cached.pop(state, None)
            if evaluation is None:
                evaluation = heuristic(state)
                evaluated += 1
            if evaluation.h == math.inf:
                continue
            if is_goal(goal, state, tol):
                return SearchResult(
                    SearchStatus.SOLVED,
                    extract(state),
                    expanded,
                    generated,
                    evaluated,
                    time.perf_counter() - t0,
                    h_init,
                )
            expanded += 1
            helpful = {op.index for op in evaluation.preferred} if preferred else set()
            for op in applicable(relaxed, state):
                child = successor(state, op)
                if child in closed or doomed(child):
                    continue
                child_g = g + 1.0
                known = parents.get(child)
                if known is not None and known[2] <= child_g:
                    continue
                parents[child] = (state, op, child_g)
                generated += 1
                counter += 1
                if lazy:
                    h = evaluation.h
                else:
                    child_eval = heuristic(child)
                    evaluated += 1
                    if child_eval.h == math.inf:
                        continue
                    cached[child] = child_eval
                    h = child_eval.h
                entry = (key(child_g, h), counter, child_g, child)
                heapq.heappush(open_lists[0], entry)
                if op.index in helpful:
                    heapq.heappush(open_lists[1], entry)
            if evaluation.h < best_h:  # progress: favour helpful successors for a while (FD's boost)
                best_h = evaluation.h
                priority_boost = 1000
                if progress is not None:
                    progress(expanded, best_h)
            elif progress is not None and expanded % 1000 == 0:
                progress(expanded, best_h)
    except _Budget:
        return SearchResult(
            SearchStatus.TIMEOUT, (), expanded, generated, evaluated, time.perf_counter() - t0, h_init
        )
    return SearchResult(
        SearchStatus.UNSOLVABLE, (), expanded, generated, evaluated, time.perf_counter() - t0, h_init
    )
