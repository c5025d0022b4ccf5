"""Numeric relaxation heuristics with helpful actions, in the line of Metric-FF and ENHSP.

Delete effects are ignored and a numeric condition that holds in the state
keeps holding (the interval relaxation: values only widen), so only the
conditions that fail now need achievers. A failing condition ``e ≥ 0`` short
of ``need`` is achieved by repeating an operator that raises ``e`` by ``Δ``
per application, ``⌈need/Δ⌉`` times (the repetition idea of ENHSP's
subgoaling heuristics), or by one application of an assignment that makes it
true. Costs propagate as in h_add (Dijkstra over atoms, conditions and
operators); the relaxed plan extracted from the best supporters gives h_FF
and the *helpful* operators: those of the relaxed plan applicable now.

An operator whose effect on the condition depends on the state (``increase
x (* v 1.5)``) or assigns counts with its gain evaluated in the state: ``need
/ gain`` applications when it raises the condition from here; when it does
not, 20 if it would once one fluent it reads moved by one (a car hired), else
1000 (sailing away from the goal at any speed). A condition on a fluent
undefined now is achieved by an assignment to it, at 20.

``math.inf`` is returned only when no operator can ever raise a failing
condition or add a missing atom, so a dead end reported here is a real one.
"""

from __future__ import annotations

import copy
import heapq
import math
from bisect import bisect_left, bisect_right
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from flexrr.deadline import Deadline
from flexrr.plan.relaxed import Form, Operator, RelaxedTask, ge_forms
from flexrr.task import expr as x
from flexrr.task.task import Goal, State

INF = math.inf
# Cost of an achiever whose contribution cannot be predicted from this state (sound but uninformed).
UNKNOWN_REPETITIONS = 20
# Cost of a state-dependent achiever that does not raise the condition from this state (it may from
# another, so the condition is not a dead end): far dearer than any achiever that does raise it.
UNHELPFUL_REPETITIONS = 1000


@dataclass(frozen=True, slots=True)
class Evaluation:
    """A heuristic value (``inf`` for a dead end), the preferred (helpful) operators, and the relaxed plan.

    ``plan`` (h_FF only) lists the relaxed plan's operators in the order of
    their h_add costs, an order in which the relaxed plan can be applied.
    """

    h: float
    preferred: tuple[Operator, ...] = ()
    plan: tuple[Operator, ...] = ()
    repetitions: tuple[int, ...] = ()  # of each operator of ``plan``


@dataclass(frozen=True, slots=True)
class Exploration:
    """What one relaxed exploration reached: costs of atoms, of the forms that failed, of operators."""

    atom_cost: list[float]
    form_cost: dict[int, float]  # the watched forms failing in the state (those not here hold)
    atom_by: dict[int, int]
    form_by: dict[int, tuple[int, int]]
    op_cost: list[float]
    applicable: list[int]  # the operators applicable in the state

    def reached(self, goal: PlanningGoal) -> bool:
        """Whether every atom and form of ``goal`` was reached (its negative atoms are relaxed away)."""
        return all(self.atom_cost[a] < INF for a in goal.atoms) and all(
            self.form_cost.get(f, 0.0) < INF for f in goal.forms
        )


class Heuristic(Protocol):
    """``(state) -> Evaluation``: every heuristic also names its preferred operators."""

    def __call__(self, state: State) -> Evaluation: ...


@dataclass(frozen=True, slots=True)
class PlanningGoal:
    """Atoms that must hold and numeric conditions (as ≥-forms of the relaxed task)."""

    atoms: tuple[int, ...]
    neg_atoms: tuple[int, ...]
    forms: tuple[int, ...]
    conditions: tuple[x.NumCondition, ...]


def planning_goal(relaxed: RelaxedTask, goal: Goal) -> PlanningGoal:
    forms = tuple(relaxed.form_id(f) for c in goal.numeric for f in ge_forms(c))
    return PlanningGoal(tuple(sorted(goal.pos)), tuple(sorted(goal.neg)), forms, goal.numeric)


def form_need(form: Form, values: Sequence[float], tol: float) -> float:
    """How much the form's expression must still rise to hold (≤ 0: it holds)."""
    expr, strict = form
    value = expr.evaluate(values)
    if math.isnan(value):
        return INF
    if strict:  # holds when value > tol
        return tol - value + 1e-9
    return -tol - value  # holds when value ≥ -tol


class NumericRelaxation:
    """h_add / h_FF over the numeric relaxation, with helpful operators; ``kind`` is ``"hadd"`` or ``"hff"``."""

    def __init__(
        self,
        relaxed: RelaxedTask,
        goal: PlanningGoal,
        kind: str = "hff",
        consumption: bool = False,
        costs: Sequence[float] | None = None,
        deadline: Deadline | None = None,
        numeric_helpful: bool = False,
    ) -> None:
        """``deadline``: checked while the achiever tables are built (~0.1 s on a large task).

        ``numeric_helpful``: every operator applicable now that raises a
        failing numeric condition of the relaxed plan by a constant is helpful
        too, not only the supporter the relaxed plan chose. Among supporters
        of equal cost that choice is arbitrary, and on a chain of conditions
        (IPC-2023 counters: ``c_i + 1 ≤ c_i+1``) it picks one direction for
        every link (all increments), which pushes the counters into their
        upper bound; with both directions helpful a pruned search gets out.
        """
        if kind not in ("hadd", "hff"):
            raise ValueError(f"unknown heuristic {kind!r}")
        if costs is not None and len(costs) != len(relaxed.operators):
            raise ValueError("one cost per operator")
        self.consumption = consumption
        # operator costs (unit by default); positive, equal within a group of identical numeric effects
        self.costs: list[float] = [1.0] * len(relaxed.operators) if costs is None else list(costs)
        self.unit = costs is None
        self.relaxed = relaxed
        self.goal = goal
        self.kind = kind
        task = relaxed.task
        self.tol = task.tolerance
        self.natoms = len(task.atoms)
        self.atom_to_ops: list[list[int]] = [[] for _ in range(self.natoms)]
        self.form_to_ops: dict[int, list[int]] = {}
        for op in relaxed.operators:
            for a in op.pre_atoms:
                self.atom_to_ops[a].append(op.index)
            for f in op.pre_conds:
                self.form_to_ops.setdefault(f, []).append(op.index)
        self.atom_pre_count = [len(op.pre_atoms) for op in relaxed.operators]
        self.no_atom_pre = [op.index for op in relaxed.operators if not op.pre_atoms]
        watched = sorted({*self.form_to_ops, *goal.forms})
        self.watched = frozenset(watched)
        self.thresholds, self.general = self._thresholds(watched)
        self.goal_atoms = frozenset(goal.atoms)
        # forms of an equality (both e ≥ 0 and -e ≥ 0 are forms): positions, which a relaxed plan moves both
        # ways, rather than resources it consumes
        self.two_sided = {
            f
            for f, (expr, strict) in enumerate(relaxed.forms)
            if not strict and (x.scale(expr, -1.0), False) in relaxed.form_ids
        }
        self.members: dict[int, list[int]] = {}
        for op in relaxed.operators:
            self.members.setdefault(relaxed.group_of[op.index], []).append(op.index)
        # per group of operators, the watched forms its constant increments raise (with the amount per
        # application) and those its other effects may change: looked up when the group fires
        self.raises: dict[int, list[tuple[int, float]]] = {}
        self.changes: dict[int, list[int]] = {}
        self.numeric_helpful = numeric_helpful
        self.raised_by: dict[int, list[int]] = {}  # form → the operators whose constant increments raise it
        for f in watched if deadline is None else deadline.ticking(watched, 64):
            for g, delta in relaxed.achievers(f):
                self.raises.setdefault(g, []).append((f, delta))
                self.raised_by.setdefault(f, []).extend(self.members[g])
            for g, _ in relaxed.complex_achievers(f):
                self.changes.setdefault(g, []).append(f)

    def _thresholds(
        self, watched: Sequence[int]
    ) -> tuple[dict[tuple[int, bool], tuple[list[float], list[int]]], list[int]]:
        """Single-fluent forms ``c·x + c0 ≥ 0`` by (fluent, sign of c), sorted by the threshold of x (found failing
        by a bisection on x), and the other (general) forms."""
        thresholds: dict[tuple[int, bool], tuple[list[float], list[int]]] = {}
        general: list[int] = []
        by_key: dict[tuple[int, bool], list[tuple[float, int]]] = {}
        for f in watched:
            expr, _ = self.relaxed.forms[f]
            if isinstance(expr, x.Linear) and len(expr.terms) == 1:
                fluent, c = expr.terms[0]
                by_key.setdefault((fluent, c > 0), []).append((-expr.const / c, f))
            else:
                general.append(f)
        for key, items in by_key.items():
            items.sort()
            thresholds[key] = ([tv for tv, _ in items], [f for _, f in items])
        return thresholds, general

    def for_goal(self, goal: PlanningGoal) -> NumericRelaxation:
        """This heuristic for another ``goal``, sharing the tables built once (tens of ms on a large task).

        Only the goal differs; its forms must be among those watched here
        (the goal's sub-goals: :mod:`flexrr.plan.serialise` asks for one per
        goal atom).
        """
        if not self.watched.issuperset(goal.forms):
            raise ValueError("the goal has forms this heuristic does not watch")
        other = copy.copy(self)
        other.goal = goal
        other.goal_atoms = frozenset(goal.atoms)
        return other

    def failing(self, values: Sequence[float]) -> dict[int, float]:
        """The watched forms that fail in ``values``, with how much they must still rise."""
        needs = self.relaxed.form_needs
        need: dict[int, float] = {}
        for f in self.general:
            n = needs[f](values)
            if n > 0:
                need[f] = n
        for (fluent, positive), (ts, fs) in self.thresholds.items():
            v = values[fluent]
            if math.isnan(v):
                for f in fs:
                    need[f] = INF
                continue
            margin = 1e-6 * max(1.0, abs(v))
            # c > 0: x ≥ t holds well inside when t < v - margin; c < 0: x ≤ t holds when t > v + margin
            candidates = fs[bisect_left(ts, v - margin) :] if positive else fs[: bisect_right(ts, v + margin)]
            for f in candidates:
                n = needs[f](values)
                if n > 0:
                    need[f] = n
        return need

    def __call__(self, state: State) -> Evaluation:
        run = self.explore(state)
        h_add = self._h_add(run.atom_cost, run.form_cost)
        if h_add == INF:
            return Evaluation(INF)
        return self._relaxed_plan(h_add, run, state.values)

    def explore(self, state: State, first: int = 0) -> Exploration:
        """The relaxed exploration from ``state`` until the goal's atoms and forms are reached, none is left, or
        (``first`` = k > 0) k goal atoms false in ``state`` are: the k nearest. Where it stops depends on the
        goal, what it reaches does not: for a union of goals, :meth:`Exploration.reached` tells each one's."""
        ops, group_of, values = self.relaxed.operators, self.relaxed.group_of, state.values
        atom_cost = [INF] * self.natoms
        for a in state.atoms:
            atom_cost[a] = 0.0
        need = self.failing(values)
        form_cost: dict[int, float] = dict.fromkeys(need, INF)
        remaining, ready = self._missing(state, need)
        fired: set[int] = set()
        costs = self.costs
        heap = self._ready(ready)  # (cost, seq, kind 0 op / 1 atom / 2 form, id)
        seq = len(ops)
        cost_sum, op_cost = [0.0] * len(ops), [INF] * len(ops)
        atom_by: dict[int, int] = {}
        form_by: dict[int, tuple[int, int]] = {}
        goal_atoms_left = sum(1 for a in self.goal.atoms if atom_cost[a] != 0.0)
        unresolved = {f for f in self.goal.forms if f in need}
        raises, changes, goal_atoms = self.raises, self.changes, self.goal_atoms
        atom_to_ops, form_to_ops = self.atom_to_ops, self.form_to_ops
        push, pop, ceil = heapq.heappush, heapq.heappop, math.ceil
        waiting: Sequence[int]
        while heap and (goal_atoms_left or unresolved):
            cost, _, kind, ident = pop(heap)
            if kind == 0:
                if op_cost[ident] != INF:
                    continue
                op_cost[ident] = cost
                op = ops[ident]
                for a in op.add:
                    if cost < atom_cost[a]:
                        atom_cost[a] = cost
                        atom_by[a] = ident
                        push(heap, (cost, seq, 1, a))
                        seq += 1
                g = group_of[ident]
                if g in fired:
                    continue
                fired.add(g)  # the group's cheapest operator is the only one that matters
                step = costs[ident]
                # the failing forms its constant increments raise, ⌈need/Δ⌉ applications each; then those
                # its other effects change
                supports = [
                    (f, max(1, ceil(n / delta - 1e-9)))
                    for f, delta in raises.get(g, ())
                    if (n := need.get(f)) is not None and n != INF
                ]
                if g in changes:
                    supports += self._complex_supports(g, op, values, need)
                for f, reps in supports:
                    candidate = cost + (reps - 1) * step
                    if candidate < form_cost[f]:
                        form_cost[f] = candidate
                        form_by[f] = (ident, reps)
                        push(heap, (candidate, seq, 2, f))
                        seq += 1
                continue
            if kind == 1:
                if cost > atom_cost[ident]:
                    continue
                if ident in goal_atoms:
                    goal_atoms_left, first = goal_atoms_left - 1, first - 1
                    if not first:
                        break
                waiting = atom_to_ops[ident]
            else:
                if cost > form_cost[ident]:
                    continue
                unresolved.discard(ident)
                waiting = form_to_ops.get(ident, ())
            for o in waiting:  # the operators that needed it: ready once nothing else is missing
                cost_sum[o] += cost
                remaining[o] -= 1
                if remaining[o] == 0:
                    push(heap, (costs[o] + cost_sum[o], seq, 0, o))
                    seq += 1
        return Exploration(atom_cost, form_cost, atom_by, form_by, op_cost, ready)

    def _ready(self, ready: Sequence[int]) -> list[tuple[float, int, int, int]]:
        """The heap of the operators ``ready`` (applicable at once), by cost (their index is their sequence
        number, so the heap pops them in the same order whatever the order of ``ready``)."""
        costs = self.costs
        heap = [(costs[o], o, 0, o) for o in ready]
        heapq.heapify(heap)
        return heap

    def _h_add(self, atom_cost: Sequence[float], form_cost: dict[int, float]) -> float:
        h_add = 0.0
        for a in self.goal.atoms:
            h_add += atom_cost[a]
        for f in self.goal.forms:
            h_add += form_cost.get(f, 0.0)
        return h_add

    def _missing(self, state: State, need: dict[int, float]) -> tuple[list[int], list[int]]:
        """Missing preconditions per operator (atoms not true, forms failing), and the operators missing none.

        The operators missing none are collected as their count drops to zero
        rather than by a scan of every operator (2.7 ms an evaluation on
        DriverLog n30, where a serialised stage's exploration takes a few ms).
        """
        remaining = list(self.atom_pre_count)
        candidates = list(self.no_atom_pre)
        for a in state.atoms:
            for o in self.atom_to_ops[a]:
                remaining[o] -= 1
                if not remaining[o]:
                    candidates.append(o)
        for f in need:
            for o in self.form_to_ops.get(f, ()):
                remaining[o] += 1
        return remaining, [o for o in candidates if not remaining[o]]

    def _complex_supports(
        self, group: int, op: Operator, values: Sequence[float], need: dict[int, float]
    ) -> list[tuple[int, int]]:
        """The failing forms that ``group`` (fired by ``op``) may change by an assignment or a state-dependent
        effect, with how many applications it takes (the constant increments are :attr:`raises`)."""
        out: list[tuple[int, int]] = []
        changes = self.changes.get(group)
        if changes:
            after: list[float] | None = None
            for f in changes:
                n = need.get(f)
                if n is None:
                    continue
                if n == INF:  # undefined now: an assignment may define it, at an unknown price
                    out.append((f, UNKNOWN_REPETITIONS))
                    continue
                if after is None:
                    after = x.apply_effects(values, op.modality.effects)
                out.append((f, self._complex_repetitions(after, f, values, n, op)))
        return out

    def _complex_repetitions(
        self, after: Sequence[float], form: int, values: Sequence[float], need: float, op: Operator
    ) -> int:
        """Applications of an operator (assignment or state-dependent effect) that leads from ``values`` to
        ``after`` needed to satisfy ``form``.

        When it does not raise the form from here: unknown if it does once one
        fluent its effects read moves by one in a direction some operator moves
        it (more cars hired, the car moves more), else unhelpful (a boat
        sailing the other way, at any speed).
        """
        expr, _ = self.relaxed.forms[form]
        gain = expr.evaluate(after) - expr.evaluate(values)
        if math.isnan(gain):
            return UNKNOWN_REPETITIONS
        if gain <= 0:
            return UNKNOWN_REPETITIONS if self._may_help(expr, op, values) else UNHELPFUL_REPETITIONS
        return max(1, math.ceil(need / gain - 1e-9))

    def _may_help(self, expr: x.NumExpr, op: Operator, values: Sequence[float]) -> bool:
        """Whether ``op`` raises ``expr`` after one of the fluents its effects read moves by one."""
        relaxed = self.relaxed
        effects = op.modality.effects
        read: set[int] = set()
        for e in effects:
            read |= e.expr.fluents()
        for f in sorted(read):
            for step, possible in ((1.0, relaxed.can_increase[f]), (-1.0, relaxed.can_decrease[f])):
                if not possible:
                    continue
                moved = list(values)
                moved[f] += step
                gain = expr.evaluate(x.apply_effects(moved, effects)) - expr.evaluate(moved)
                if gain > 0:
                    return True
        return False

    def _relaxed_plan(self, h_add: float, run: Exploration, values: Sequence[float]) -> Evaluation:
        ops = self.relaxed.operators
        atom_cost, form_cost, atom_by, form_by, op_cost = (
            run.atom_cost,
            run.form_cost,
            run.atom_by,
            run.form_by,
            run.op_cost,
        )
        chosen: dict[int, int] = {}  # operator → repetitions
        stack_atoms = [a for a in self.goal.atoms if atom_cost[a] > 0]
        stack_forms = [f for f in self.goal.forms if form_cost.get(f, 0.0) > 0]
        seen_atoms: set[int] = set()
        seen_forms: set[int] = set()
        while stack_atoms or stack_forms:
            if stack_atoms:
                a = stack_atoms.pop()
                if a in seen_atoms:
                    continue
                seen_atoms.add(a)
                o, reps = atom_by[a], 1
            else:
                f = stack_forms.pop()
                if f in seen_forms:
                    continue
                seen_forms.add(f)
                o, reps = form_by[f]
            if chosen.get(o, 0) >= reps:
                continue
            first = o not in chosen
            chosen[o] = reps
            if first:
                op = ops[o]
                stack_atoms.extend(p for p in op.pre_atoms if atom_cost[p] > 0)
                stack_forms.extend(f for f in op.pre_conds if form_cost.get(f, 0.0) > 0)
        costs = self.costs
        helpful = {o for o in chosen if op_cost[o] == costs[o]}
        if self.numeric_helpful:
            ready = set(run.applicable)
            helpful.update(o for f in seen_forms for o in self.raised_by.get(f, ()) if o in ready)
        preferred = tuple(ops[o] for o in sorted(helpful))
        h = h_add if self.kind == "hadd" else float(sum(costs[o] * reps for o, reps in chosen.items()))
        if self.consumption:
            h += self._consumption_repairs(chosen, values, op_cost)
        order = sorted(chosen, key=lambda o: (op_cost[o], o)) if self.kind == "hff" else []
        return Evaluation(h, preferred, tuple(ops[o] for o in order), tuple(chosen[o] for o in order))

    def _consumption_repairs(
        self, chosen: dict[int, int], values: Sequence[float], op_cost: Sequence[float]
    ) -> float:
        """Applications of producers needed to cover what the relaxed plan consumes.

        The interval relaxation lets a condition that holds now hold for ever,
        so a relaxed plan may drive a rover on empty. Summing the constant
        increments of the relaxed plan's operators and re-checking their
        conditions on the resulting values tells how short it falls; each
        shortfall is covered by the best producer's repetitions, plus, when
        no operator of the producer's group is in the relaxed plan, what its
        preconditions cost (h_add; nothing when the propagation stopped
        before reaching it).
        """
        ops = self.relaxed.operators
        delta: dict[int, float] = {}
        forms: set[int] = set(self.goal.forms)
        for o, reps in chosen.items():
            for f, k in ops[o].increments:
                delta[f] = delta.get(f, 0.0) + reps * k
            forms.update(ops[o].pre_conds)
        if not delta:
            return 0.0
        extra: dict[int, int] = {}
        for form in forms:
            expr, strict = self.relaxed.forms[form]
            if not isinstance(expr, x.Linear) or form in self.two_sided:
                continue
            shift = sum(w * delta.get(f, 0.0) for f, w in expr.terms)
            if shift >= 0:
                continue
            shortfall = -(expr.evaluate(values) + shift) + (self.tol if strict else 0.0)
            if not shortfall > 0:  # nan: undefined now
                continue
            producers = self.relaxed.achievers(form)
            if not producers:
                continue
            group, gain = max(producers, key=lambda p: p[1])
            extra[group] = max(extra.get(group, 0), math.ceil(shortfall / gain - 1e-9))
        reach = 0.0
        in_plan = {self.relaxed.group_of[o] for o in chosen}
        for group in extra:
            if group in in_plan:
                continue
            members = self.members[group]
            best = min(op_cost[o] - self.costs[o] for o in members)
            if best != INF:
                reach += best
        return float(sum(extra.values())) + reach


class GoalCount:
    """The number of goal atoms missing and goal conditions failing: cheap, blind to how far they are.

    With ties broken by path cost (see :func:`flexrr.plan.search.best_first`)
    greedy search on it runs a uniform-cost search from one goal reached to
    the next: on routing tasks, the nearest goal first.
    """

    def __init__(self, relaxed: RelaxedTask, goal: PlanningGoal) -> None:
        self.forms = [relaxed.forms[f] for f in goal.forms]
        self.goal = goal
        self.tol = relaxed.task.tolerance

    def __call__(self, state: State) -> Evaluation:
        atoms = state.atoms
        missing = sum(1 for a in self.goal.atoms if a not in atoms)
        missing += sum(1 for a in self.goal.neg_atoms if a in atoms)
        missing += sum(1 for f in self.forms if form_need(f, state.values, self.tol) > 0)
        return Evaluation(float(missing))
