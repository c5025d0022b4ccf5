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
import operator
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from enum import Enum

from flexrr.deadline import Deadline, OutOfTime
from flexrr.plan.heuristic import Evaluation, Heuristic, PlanningGoal
from flexrr.plan.lookahead import lookahead, walk
from flexrr.plan.relaxed import Operator, RelaxedTask
from flexrr.plan.step import applicable, successor
from flexrr.task import expr as x
from flexrr.task.expr import EffectOp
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


def relevant_fluents(relaxed: RelaxedTask, goal: PlanningGoal) -> tuple[int, ...]:
    """Fluents that a precondition or the goal reads, directly or through the effects that set them.

    The others (metric accumulators such as fuel used) cannot change what is
    reachable, so states that differ only in them are duplicates for search.
    """
    relevant: set[int] = set()
    for c in goal.conditions:
        relevant |= c.expr.fluents()
    for op in relaxed.operators:
        for c in op.modality.preconditions:
            relevant |= c.expr.fluents()
        for ce in op.action.conditional:
            relevant |= {f for o in ce.condition for c in o.numeric for f in c.expr.fluents()}
    changed = True
    while changed:
        changed = False
        for op in relaxed.operators:
            for e in (*op.modality.effects, *(e for ce in op.action.conditional for e in ce.effects)):
                if e.target in relevant:
                    new = e.expr.fluents() - relevant
                    if new:
                        relevant |= new
                        changed = True
    return tuple(sorted(relevant))


def sound_dominance(
    relaxed: RelaxedTask, goal: PlanningGoal, key: Sequence[int], deadline: Deadline | None = None
) -> list[tuple[int, float]]:
    """Key fluents of which more (+1) or less (-1) never hurts: dominance that keeps the search complete.

    A fluent qualifies when every precondition and goal condition reads it
    linearly with one sign, and no effect reads it (each effect on it is a
    change by an amount the other state would add too, or an assignment):
    then from a state that agrees on everything else and is at least as
    good on each such fluent, every plan of the other state applies and
    reaches the goal.
    """
    keyed = set(key)
    sign: dict[int, float] = {}
    mixed: set[int] = set()

    def note(form: int) -> None:
        expr = relaxed.forms[form][0]
        if not isinstance(expr, x.Linear):
            mixed.update(expr.fluents() & keyed)
            return
        for f, c in expr.terms:
            if f in keyed and sign.setdefault(f, 1.0 if c > 0 else -1.0) != (1.0 if c > 0 else -1.0):
                mixed.add(f)

    for f in goal.forms:
        note(f)
    for op in (deadline or Deadline.none()).ticking(relaxed.operators):
        for f in op.pre_conds:
            note(f)
        for e in op.modality.effects:
            mixed.update(e.expr.fluents() & keyed)
            if e.op not in (EffectOp.INCREASE, EffectOp.DECREASE, EffectOp.ASSIGN):
                mixed.add(e.target)
        for ce in op.action.conditional:  # a condition or a conditional effect on a fluent: no dominance
            mixed.update(f for o in ce.condition for c in o.numeric for f in c.expr.fluents())
            mixed.update(f for e in ce.effects for f in (e.target, *e.expr.fluents()))
    return [(f, d) for f, d in sorted(sign.items()) if f not in mixed]


def is_goal(goal: PlanningGoal, state: State, tol: float) -> bool:
    atoms = state.atoms
    if any(a not in atoms for a in goal.atoms) or any(a in atoms for a in goal.neg_atoms):
        return False
    return all(c.holds(state.values, tol) for c in goal.conditions)


def nodes_left(max_nodes: int | None, used: int) -> int | None:
    """What is left of a node budget after ``used`` expansions (``None``: no budget)."""
    return None if max_nodes is None else max(0, max_nodes - used)


class _Budget(Exception):
    pass


@dataclass(frozen=True, slots=True)
class SearchOptions:
    """How :func:`best_first` searches; the defaults are lazy greedy best-first with helpful operators.

    ``key`` orders the open lists (greedy: h, weighted A*: g + w·h). ``lazy``
    evaluates a state when it is expanded (its children queued with the
    parent's value); ``preferred`` keeps a second open list per heuristic
    for successors reached by helpful operators. ``max_nodes`` bounds the
    expansions and ``progress(expanded, h)`` hears of each new best h.

    ``costs`` gives each operator's cost (default 1): g sums them, and
    successors are generated cheapest first (for lazy search, where siblings
    share their parent's value, that is the tie-break). ``key_fluents``
    replaces the fluents that tell states apart (default: the relevant ones,
    which keeps the search complete); a coarser key merges states that a
    complete search would keep apart. ``dominance`` lists key fluents with
    the direction in which more is better (+1 or -1): a successor is
    dropped when a state already reached (by a path no dearer, unless the
    search is greedy) agrees with it on everything else and is at least as
    good on each of them; :func:`sound_dominance` gives fluents for which
    that keeps the search complete. With ``lookahead`` every expanded state
    also gets the state its first heuristic's relaxed plan leads to, applied
    as far as it goes (:func:`flexrr.plan.lookahead.lookahead`, YAHSP's idea), as one more
    successor, evaluated at once and queued in every list; with
    ``repeat_lookahead`` each operator as often as the relaxed plan repeats
    it, and the walk stops on a repeated state rather than a repeated set of
    atoms.
    With ``walk`` the state :func:`flexrr.plan.lookahead.walk` reaches is one more such successor.
    With ``prune`` only the helpful successors of a state are generated,
    unless each leads back to the state (ENHSP's helpful-action pruning):
    incomplete, so a pruned search that runs out of states ends as
    ``TIMEOUT`` (no answer), never ``UNSOLVABLE``. With ``deep_ties`` the second open list of each
    heuristic holds every successor, ties broken toward the deeper state
    (the first breaks them first in, first out), the two used in turn, and
    a state is queued once (a cheaper path found later only becomes its
    parent): on a plateau one list explores breadth-first and the other
    follows one path through it (IPC-2023 counters p09: 4 s where
    breadth-first alone needs 30 s; p18 needs breadth-first).
    ``step_cost(before, after, steps)``, when given, replaces ``costs`` in g
    with what the steps really spent (costs then only order the successors).
    """

    key: Key = greedy
    lazy: bool = True
    preferred: bool = True
    max_nodes: int | None = None
    progress: Callable[[int, float], None] | None = None
    costs: Sequence[float] | None = None
    key_fluents: Sequence[int] | None = None
    dominance: Sequence[tuple[int, float]] = ()
    lookahead: bool = False
    repeat_lookahead: bool = False
    walk: bool = False
    step_cost: Callable[[State, State, int], float] | None = None
    prune: bool = False
    deep_ties: bool = False


#: The default: lazy greedy best-first search with helpful operators, no budget.
DEFAULT_OPTIONS = SearchOptions()

Entry = tuple[float, float, int, float, State]  # (priority, tie, counter, g, state)
StateKey = tuple[frozenset[int], tuple[float, ...]]


class _OpenLists:
    """Lists 2k and 2k+1: the regular and the preferred list of heuristic k, used in turn (FD's alternation).

    After progress on heuristic k its preferred list is favoured for a while
    (``boost``, Fast Downward's boost of preferred successors). With
    ``deep``, list 2k+1 holds every entry instead, its ties going to the
    deeper state (see ``SearchOptions.deep_ties``), and nothing is boosted.
    """

    def __init__(self, heuristics: int, deep: bool = False) -> None:
        self.lists: list[list[Entry]] = [[] for _ in range(2 * heuristics)]
        self.boost = [0] * heuristics
        self.turn = 0
        self.deep = deep

    def push(self, k: int, entry: Entry, preferred: bool) -> None:
        heapq.heappush(self.lists[2 * k], entry)
        if self.deep:
            key, _, counter, g, state = entry
            heapq.heappush(self.lists[2 * k + 1], (key, -g, counter, g, state))
        elif preferred:
            heapq.heappush(self.lists[2 * k + 1], entry)

    def pick(self) -> int:
        """The list to pop next (boosted preferred lists first, then in turn); -1 when all are empty."""
        for k in range(len(self.boost)):
            if self.boost[k] > 0 and self.lists[2 * k + 1]:
                self.boost[k] -= 1
                return 2 * k + 1
        for _ in range(len(self.lists)):
            which = self.turn
            self.turn = (self.turn + 1) % len(self.lists)
            if self.lists[which]:
                return which
        return -1

    def pop(self, which: int) -> Entry:
        return heapq.heappop(self.lists[which])


def picker(indices: Sequence[int]) -> Callable[[Sequence[float]], tuple[float, ...]]:
    """``values ↦ tuple(values[i] for i in indices)``, by :func:`operator.itemgetter` (which returns a bare
    value for one index and cannot take none)."""
    if not indices:
        return lambda values: ()
    if len(indices) == 1:
        (i,) = indices
        return lambda values: (values[i],)
    return operator.itemgetter(*indices)


#: How many of the states reached with the same atoms and plain fluents a new state is compared with.
DOMINANCE_WINDOW = 32


class _Dominance:
    """States reached, grouped by everything but the ranked fluents (see ``SearchOptions.dominance``)."""

    def __init__(self, relevant: Sequence[int], dominance: Sequence[tuple[int, float]], blind: bool) -> None:
        self.ranked = [f for f, _ in dominance]
        self.plain = tuple(f for f in relevant if f not in set(self.ranked))
        self.pick_plain = picker(self.plain)
        self.signs = [d for _, d in dominance]
        self.blind = blind  # greedy search does not care how dear a path was: dominance alone decides
        self.reached: dict[object, list[tuple[tuple[float, ...], float, float]]] = {}

    def dominated(self, state: State, g: float) -> bool:
        """True when a state reached no dearer is at least as good on every ranked fluent (then recorded)."""
        values = state.values
        base = (state.atoms, self.pick_plain(values))
        mine = tuple(values[f] * d for f, d in zip(self.ranked, self.signs, strict=True))
        total = sum(mine)
        seen = self.reached.setdefault(base, [])
        blind = self.blind
        # the newest states only: a bucket may hold thousands, and checking fewer only prunes less; a
        # state at least as good on every fluent is at least as good in their sum
        for other, other_total, cost in seen[-DOMINANCE_WINDOW:]:
            if other_total >= total and (blind or cost <= g) and all(map(operator.ge, other, mine)):
                return True
        seen.append((mine, total, g))
        return False


class _Search:
    """The state of one :func:`best_first` run: open and closed lists, parents, evaluations, counts."""

    def __init__(
        self,
        relaxed: RelaxedTask,
        goal: PlanningGoal,
        heuristics: list[Heuristic],
        options: SearchOptions,
        clock: Deadline,
        dead_forms: list[int],
    ) -> None:
        self.relaxed = relaxed
        self.goal = goal
        self.heuristics = heuristics
        self.options = options
        self.clock = clock
        self.dead_forms = dead_forms
        self.tol = relaxed.task.tolerance
        self.relevant = (
            relevant_fluents(relaxed, goal) if options.key_fluents is None else tuple(options.key_fluents)
        )
        self.pick = picker(self.relevant)
        self.goal_atoms = frozenset(goal.atoms)
        # with a coarser key, modalities that change no key fluent lead to one state: the first applicable
        # (the cheapest, with costs) stands for them all
        self.keyless = relaxed.keyless(self.relevant) if options.key_fluents is not None else None
        self.dominance = _Dominance(self.relevant, options.dominance, options.key is greedy)
        self.parents: dict[object, tuple[State | None, tuple[Operator, ...], float]] = {}
        self.closed: set[object] = set()
        self.open = _OpenLists(len(heuristics), options.deep_ties)
        self.cached: dict[State, list[Evaluation]] = {}
        self.best: list[float] = []
        self.counter = 0
        self.expanded = self.generated = self.evaluated = 0

    def key_of(self, state: State) -> StateKey:
        return state.atoms, self.pick(state.values)

    def evaluate(self, state: State) -> list[Evaluation]:
        self.evaluated += 1
        return [h(state) for h in self.heuristics]

    def doomed(self, state: State) -> bool:
        """A goal condition that can only get worse is already violated."""
        if not self.dead_forms:
            return False
        needs, values = self.relaxed.form_needs, state.values
        return any(needs[f](values) > 0 for f in self.dead_forms)

    def path_g(self, g: float, before: State, after: State, steps: Sequence[Operator]) -> float:
        """g after ``steps`` from ``before`` to ``after``: what they spent, else their costs (1 each)."""
        step_cost, costs = self.options.step_cost, self.options.costs
        if step_cost is not None:
            return g + step_cost(before, after, len(steps))
        return g + sum(1.0 if costs is None else costs[op.index] for op in steps)

    def extract(self, state: State) -> tuple[Operator, ...]:
        ops: list[Operator] = []
        current: State | None = state
        while current is not None:
            parent, steps, _ = self.parents[self.key_of(current)]
            ops.extend(reversed(steps))
            current = parent
        return tuple(reversed(ops))

    def result(
        self, status: SearchStatus, t0: float, h_init: float, plan: tuple[Operator, ...] = ()
    ) -> SearchResult:
        return SearchResult(
            status, plan, self.expanded, self.generated, self.evaluated, time.perf_counter() - t0, h_init
        )

    def seed(self, start: State, first: list[Evaluation]) -> None:
        for k, e in enumerate(first):
            self.open.push(k, (self.options.key(0.0, e.h), 0.0, self.counter, 0.0, start), False)
        self.cached[start] = first
        self.best = [e.h for e in first]

    def check_budget(self) -> None:
        max_nodes = self.options.max_nodes
        if max_nodes is not None and self.expanded >= max_nodes:
            raise _Budget
        if self.clock.expired():  # every expansion: one evaluation may take tens of ms on large tasks
            raise _Budget

    def step(self, which: int) -> State | None:
        """Pop from list ``which`` and expand it; the state if it is a goal."""
        _, _, _, g, state = self.open.pop(which)
        state_key = self.key_of(state)
        if state_key in self.closed:
            return None
        self.closed.add(state_key)
        evaluations = self.cached.pop(state, None)
        if evaluations is None:
            evaluations = self.evaluate(state)
        if any(e.h == math.inf for e in evaluations):
            return None
        if is_goal(self.goal, state, self.tol):
            return state
        self.expanded += 1
        self.successors(state, g, evaluations)
        if self.options.lookahead and evaluations[0].plan:
            plan = evaluations[0].plan
            if self.options.repeat_lookahead:
                plan = tuple(
                    op for op, k in zip(plan, evaluations[0].repetitions, strict=True) for _ in range(k)
                )
            self.look_ahead(state, g, plan)
        if self.options.walk and evaluations[0].plan:
            first = evaluations[0]
            self.queue_far(
                state,
                g,
                *walk(self.relaxed, state, self.goal, first.plan, first.repetitions, self.tol, self.clock),
            )
        self.note_progress(evaluations)
        return None

    def successors(self, state: State, g: float, evaluations: list[Evaluation]) -> None:
        """Generate and queue the children of ``state`` (cheapest first with costs).

        With ``prune``, the helpful ones only, unless each of them leads back
        to ``state`` (a helpful operator may change nothing yet: adding a rate
        of zero).
        """
        options = self.options
        helpful = {op.index for e in evaluations for op in e.preferred} if options.preferred else set()
        ops: Iterable[Operator] = applicable(self.relaxed, state)
        costs = options.costs
        if costs is not None:
            ops = sorted(ops, key=lambda o: costs[o.index])
        if options.prune and helpful:
            ops = list(ops)
            if self.generate(state, g, [op for op in ops if op.index in helpful], evaluations, helpful):
                return
            ops = [op for op in ops if op.index not in helpful]
        self.generate(state, g, ops, evaluations, helpful)

    def generate(
        self,
        state: State,
        g: float,
        ops: Iterable[Operator],
        evaluations: list[Evaluation],
        helpful: set[int],
    ) -> bool:
        """Queue the children of ``state`` by ``ops`` (one for the modalities of an action that no key fluent
        tells apart); whether one of them is another state."""
        stood_for: set[int] = set()
        here = self.key_of(state)
        moved = False
        for op in ops:
            if self.keyless is not None and self.keyless[op.index]:
                if id(op.action) in stood_for:
                    continue
                stood_for.add(id(op.action))
            moved |= self.child(state, here, g, op, evaluations, op.index in helpful)
        return moved

    def child(
        self,
        state: State,
        here: StateKey,
        g: float,
        op: Operator,
        evaluations: list[Evaluation],
        helpful: bool,
    ) -> bool:
        """Queue the child of ``state`` (whose key is ``here``) by ``op``; whether it is another state."""
        child = successor(state, op, self.tol)
        child_key = self.key_of(child)
        if child_key == here:
            return False
        if child_key in self.closed or self.doomed(child):
            return True
        child_g = self.path_g(g, state, child, (op,))
        known = self.parents.get(child_key)
        if known is not None and known[2] <= child_g:
            return True
        if known is not None and self.open.deep:  # queued once: a cheaper path only becomes its parent
            self.parents[child_key] = (state, (op,), child_g)
            return True
        if self.dominance.ranked and known is None and self.dominance.dominated(child, child_g):
            return True
        self.parents[child_key] = (state, (op,), child_g)
        self.generated += 1
        self.counter += 1
        values = self.child_values(child, evaluations)
        if values is None:
            return True
        tie = self.tie(state, op, child_g)
        for k, h in enumerate(values):
            self.open.push(k, (self.options.key(child_g, h), tie, self.counter, child_g, child), helpful)
        return True

    def child_values(self, child: State, evaluations: list[Evaluation]) -> list[float] | None:
        """The child's heuristic values: the parent's when lazy, else its own (None: a dead end)."""
        if self.options.lazy:
            return [e.h for e in evaluations]
        if self.clock.expired():
            raise _Budget
        child_evals = self.evaluate(child)
        if any(e.h == math.inf for e in child_evals):
            return None
        self.cached[child] = child_evals
        return [e.h for e in child_evals]

    def tie(self, state: State, op: Operator, child_g: float) -> float:
        """Equal keys: with costs, a step that achieves a goal atom first, then the cheaper path."""
        if self.options.costs is None:
            return 0.0
        if any(a in self.goal_atoms and a not in state.atoms for a in op.action.add):
            return child_g - 1e6
        return child_g

    def look_ahead(self, state: State, g: float, plan: Sequence[Operator]) -> None:
        """Queue the state the relaxed plan leads to (in every list), if it is new and alive."""
        steps, far = lookahead(
            self.relaxed, state, plan, self.options.costs, self.tol, self.options.repeat_lookahead
        )
        self.queue_far(state, g, steps, far)

    def queue_far(self, state: State, g: float, steps: Sequence[Operator], far: State) -> None:
        """Queue ``far``, reached from ``state`` by ``steps`` (in every list, first), if it is new and alive."""
        far_key = self.key_of(far)
        if len(steps) < 2 or far_key in self.closed or far_key in self.parents or self.doomed(far):
            return
        far_g = self.path_g(g, state, far, steps)
        self.parents[far_key] = (state, tuple(steps), far_g)
        far_evals = self.evaluate(far)
        self.generated += 1
        if any(e.h == math.inf for e in far_evals):
            return
        self.cached[far] = far_evals
        self.counter += 1
        for k, e in enumerate(far_evals):
            self.open.push(k, (self.options.key(far_g, e.h), -math.inf, self.counter, far_g, far), True)

    def note_progress(self, evaluations: list[Evaluation]) -> None:
        """Progress on heuristic k favours its helpful successors for a while (FD's boost)."""
        progress = self.options.progress
        for k, e in enumerate(evaluations):
            if e.h < self.best[k]:
                self.best[k] = e.h
                self.open.boost[k] = 0 if self.open.deep else 1000
                if progress is not None and k == 0:
                    progress(self.expanded, e.h)
        if progress is not None and self.expanded % 1000 == 0:
            progress(self.expanded, self.best[0])


def _dead_forms(relaxed: RelaxedTask, start: State, goal: PlanningGoal, clock: Deadline) -> list[int]:
    """The goal's forms that can only get worse from ``start``: violated once, a dead end.

    A goal without forms needs no direction analysis (0.2 s on DriverLog n30,
    once per stage of a serialised search, each from another state).
    """
    if not goal.forms:
        return []
    up, down = relaxed.directions(start.values, clock)
    return [f for f in goal.forms if relaxed.can_only_decrease(f, up, down)]


def best_first(
    relaxed: RelaxedTask,
    start: State,
    goal: PlanningGoal,
    heuristics: Heuristic | Sequence[Heuristic],
    options: SearchOptions = DEFAULT_OPTIONS,
    deadline: Deadline | None = None,
) -> SearchResult:
    """Search from ``start`` to ``goal`` as ``options`` say (greedy: h, weighted A*: g + w·h).

    With several heuristics there is one open list per heuristic (and one
    more per heuristic for helpful successors), used in turn, as Fast
    Downward's alternation does: a plateau of one heuristic is often a slope
    of the other.
    """
    t0 = time.perf_counter()
    clock = deadline if deadline is not None else Deadline.none()
    if clock.expired():
        return SearchResult(SearchStatus.TIMEOUT, (), 0, 0, 0, 0.0, math.inf)
    hs: list[Heuristic] = list(heuristics) if isinstance(heuristics, Sequence) else [heuristics]
    try:
        dead_forms = _dead_forms(relaxed, start, goal, clock)
    except OutOfTime:
        return SearchResult(SearchStatus.TIMEOUT, (), 0, 0, 0, time.perf_counter() - t0, math.inf)
    search = _Search(relaxed, goal, hs, options, clock, dead_forms)
    first = search.evaluate(start)
    h_init = first[0].h
    if clock.expired():
        return search.result(SearchStatus.TIMEOUT, t0, h_init)
    search.parents[search.key_of(start)] = (None, (), 0.0)
    if any(e.h == math.inf for e in first) or search.doomed(start):
        return search.result(SearchStatus.UNSOLVABLE, t0, h_init)
    search.seed(start, first)
    try:
        while (which := search.open.pick()) >= 0:
            search.check_budget()
            found = search.step(which)
            if found is not None:
                return search.result(SearchStatus.SOLVED, t0, h_init, search.extract(found))
    except _Budget:
        return search.result(SearchStatus.TIMEOUT, t0, h_init)
    # a pruned search that runs out of states proves nothing: no answer, as if out of time
    return search.result(SearchStatus.TIMEOUT if options.prune else SearchStatus.UNSOLVABLE, t0, h_init)
