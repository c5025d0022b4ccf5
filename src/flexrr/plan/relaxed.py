"""The planning view of a task: operators (action × modality) and their numeric relaxation.

Every ground action in every modality is one operator (the flattening of
Fig. 3.2 without leaving the task). For the heuristic, each numeric condition
``Σ wᵢxᵢ + w₀ ≥ 0`` (strict and ``=`` conditions are split into such forms) is
a node of the relaxation, and an operator *contributes* to it by
``Σ wᵢ·kᵢ`` per application when its effects on the xᵢ are constant
increments kᵢ (after static folding), or by re-evaluating the condition
after the effect when the effect is an assignment or depends on the state.

Monotonicity is also decided here: a fluent that every operator only
increases (time, fuel used) makes an upper-bound goal on it a dead end once
violated.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

from flexrr.deadline import Deadline
from flexrr.plan import compiled
from flexrr.task import expr as x
from flexrr.task.expr import EffectOp
from flexrr.task.task import GroundAction, GroundModality, Task

Form = tuple[x.NumExpr, bool]  # (expr, strict): expr ≥ 0, or expr > 0 when strict


@contextmanager
def gc_paused() -> Iterator[None]:
    """The cyclic garbage collector off while the block runs (and back on after, if it was on).

    Compiling a large task allocates hundreds of thousands of small objects
    and no garbage cycles; each allocation burst triggers collections that
    scan every object alive: on DriverLog n30 (9,096 operators) 1.17 s
    with them, 0.41 s without.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def ge_forms(cond: x.NumCondition) -> list[Form]:
    """``expr op 0`` as one or two conditions ``e ≥ 0`` / ``e > 0``."""
    e = cond.expr
    neg = x.scale(e, -1.0)
    if cond.op == ">=":
        return [(e, False)]
    if cond.op == ">":
        return [(e, True)]
    if cond.op == "<=":
        return [(neg, False)]
    if cond.op == "<":
        return [(neg, True)]
    return [(e, False), (neg, False)]


@dataclass(frozen=True, slots=True)
class Operator:
    """One (ground action, modality) pair: what search applies."""

    index: int
    action: GroundAction
    modality: GroundModality
    pre_atoms: tuple[int, ...]
    pre_conds: tuple[int, ...]  # ids of ≥-forms
    add: tuple[int, ...]
    # effects on fluents: constant increments, and the rest (assign / state-dependent)
    increments: tuple[tuple[int, float], ...]
    complex_targets: tuple[int, ...]
    # the modality's numeric preconditions (with the task's tolerance) and effects, compiled for search
    holds: compiled.Predicate = field(compare=False, repr=False)
    effects: compiled.Effects = field(compare=False, repr=False)


def _members(operators: Sequence[Operator], group_of: Sequence[int], groups: int) -> list[list[Operator]]:
    """The operators of each group, by index."""
    members: list[list[Operator]] = [[] for _ in range(groups)]
    for op in operators:
        members[group_of[op.index]].append(op)
    return members


class RelaxedTask:
    """Operators of a task and the static data its heuristics use, compiled once per task."""

    def __init__(self, task: Task, deadline: Deadline | None = None) -> None:
        """Compile ``task``; with a ``deadline``, :class:`~flexrr.deadline.OutOfTime` once it has passed."""
        with gc_paused():
            self._compile(task, deadline if deadline is not None else Deadline.none())

    def _compile(self, task: Task, clock: Deadline) -> None:
        self.task = task
        self.forms: list[Form] = []
        self.form_needs: list[compiled.Evaluator] = []  # how much each must still rise, compiled
        self.form_ids: dict[tuple[object, bool], int] = {}
        self.operators: list[Operator] = []
        for action in task.actions:
            if action.blocked:
                continue
            for modality in action.modalities:
                if modality.blocked:
                    continue
                self.operators.append(self._operator(len(self.operators), action, modality))
                if (len(self.operators) & 63) == 0:
                    clock.check()
        nfl = len(task.fluents)
        self.can_increase = [False] * nfl
        self.can_decrease = [False] * nfl
        for op in clock.ticking(self.operators):
            for f, k in op.increments:
                if k > 0:
                    self.can_increase[f] = True
                elif k < 0:
                    self.can_decrease[f] = True
            for f in op.complex_targets:
                self.can_increase[f] = self.can_decrease[f] = True
        # operators indexed by one precondition atom, to generate successors quickly
        self.by_atom: dict[int, list[Operator]] = {}
        self.no_atom_pre: list[Operator] = []
        for op in clock.ticking(self.operators):
            if op.pre_atoms:
                self.by_atom.setdefault(min(op.pre_atoms), []).append(op)
            else:
                self.no_atom_pre.append(op)
        # operators with identical numeric effects form a group: to the relaxation they are the same achiever
        groups: dict[object, int] = {}
        self.group_of: list[int] = []
        for op in clock.ticking(self.operators):
            self.group_of.append(
                groups.setdefault(
                    (
                        op.increments,
                        tuple(
                            (e.op, e.target, e.expr)
                            for e in op.modality.effects
                            if e.target in op.complex_targets
                        ),
                    ),
                    len(groups),
                )
            )
        self.groups = len(groups)
        self._members = _members(self.operators, self.group_of, self.groups)
        # operators by the fluents they increment by a constant, or change otherwise
        self.increments_of: dict[int, list[tuple[Operator, float]]] = {}
        self.complex_of: dict[int, list[Operator]] = {}
        for op in clock.ticking(self.operators):
            for f, k in op.increments:
                self.increments_of.setdefault(f, []).append((op, k))
            for f in op.complex_targets:
                self.complex_of.setdefault(f, []).append(op)
        # every operator of a ground action (its modalities), by the action's identity
        self.modalities_of: dict[int, list[Operator]] = {}
        for op in clock.ticking(self.operators):
            self.modalities_of.setdefault(id(op.action), []).append(op)
        # effects that cannot be undefined in a state without undefined values (no division, no scaling
        # down by a value that may be zero)
        self.total_effects = [
            all(
                isinstance(e.expr, x.Linear) and (e.op != EffectOp.SCALE_DOWN or e.expr.is_constant)
                for e in op.modality.effects
            )
            for op in clock.ticking(self.operators)
        ]
        self._contrib_cache: dict[int, list[tuple[int, float]]] = {}
        self._directions: tuple[tuple[float, ...], tuple[bool, ...], tuple[bool, ...]] | None = None
        self._complex_cache: dict[int, list[tuple[int, Operator]]] = {}
        self._keyless: tuple[tuple[int, ...], tuple[bool, ...]] | None = None

    def form_id(self, form: Form) -> int:
        key = (form[0], form[1])
        fid = self.form_ids.get(key)
        if fid is None:
            fid = self.form_ids[key] = len(self.forms)
            self.forms.append(form)
            self.form_needs.append(compiled.need(form[0], form[1], self.task.tolerance))
        return fid

    def _operator(self, index: int, action: GroundAction, modality: GroundModality) -> Operator:
        conds = tuple(self.form_id(f) for c in modality.preconditions for f in ge_forms(c))
        increments: dict[int, float] = {}
        complex_targets: set[int] = set()
        for e in modality.effects:
            expr = e.expr
            constant = isinstance(expr, x.Linear) and expr.is_constant
            if constant and e.op in (EffectOp.INCREASE, EffectOp.DECREASE):
                assert isinstance(expr, x.Linear)
                k = expr.const if e.op == EffectOp.INCREASE else -expr.const
                increments[e.target] = increments.get(e.target, 0.0) + k
            else:
                complex_targets.add(e.target)
        # conditional effects, relaxed: their adds as if the condition held; a fluent they change is
        # re-evaluated after the (unconditional) effects, which is what the relaxation can predict of it
        add = action.add.union(*(ce.add for ce in action.conditional))
        complex_targets.update(e.target for ce in action.conditional for e in ce.effects)
        for f in complex_targets:
            increments.pop(f, None)
        return Operator(
            index,
            action,
            modality,
            tuple(sorted(action.pre_pos)),
            conds,
            tuple(sorted(add)),
            tuple(sorted(increments.items())),
            tuple(sorted(complex_targets)),
            compiled.conjunction(modality.preconditions, self.task.tolerance),
            compiled.effects(modality.effects),
        )

    def keyless(self, key: Sequence[int]) -> Sequence[bool]:
        """Per operator: whether it changes no fluent of ``key`` (and has no conditional effect).

        Searches on a coarser state key ask for it once each; a serialised
        skeleton search runs one search per goal atom (0.04 s each on
        DriverLog n30), so the last answer is remembered.
        """
        wanted = tuple(key)
        if self._keyless is None or self._keyless[0] != wanted:
            keyed = set(wanted)
            flags = tuple(
                not op.action.conditional and not any(e.target in keyed for e in op.modality.effects)
                for op in self.operators
            )
            self._keyless = (wanted, flags)
        return self._keyless[1]

    def members_of(self, group: int) -> Sequence[Operator]:
        """The operators of a group (identical numeric effects), by index."""
        return self._members[group]

    def achievers(self, form: int) -> list[tuple[int, float]]:
        """Groups of operators whose constant increments move form ``form`` up, with the amount per application."""
        cached = self._contrib_cache.get(form)
        if cached is not None:
            return cached
        expr, _ = self.forms[form]
        out: list[tuple[int, float]] = []
        if isinstance(expr, x.Linear):
            deltas: dict[int, float] = {}
            for f, w in expr.terms:
                for op, k in self.increments_of.get(f, ()):
                    deltas[op.index] = deltas.get(op.index, 0.0) + w * k
            best: dict[int, float] = {}
            for i, d in deltas.items():
                if d > 1e-12:
                    g = self.group_of[i]
                    best[g] = max(best.get(g, 0.0), d)
            out = sorted(best.items())
        self._contrib_cache[form] = out
        return out

    def complex_achievers(self, form: int) -> list[tuple[int, Operator]]:
        """Groups (with one representative) having an assignment or state-dependent effect the form reads."""
        cached = self._complex_cache.get(form)
        if cached is not None:
            return cached
        expr, _ = self.forms[form]
        found: dict[int, Operator] = {}
        for f in expr.fluents():
            for op in self.complex_of.get(f, ()):
                found.setdefault(self.group_of[op.index], op)
        out = sorted(found.items())
        self._complex_cache[form] = out
        return out

    def directions(
        self, values: Sequence[float], deadline: Deadline | None = None
    ) -> tuple[list[bool], list[bool]]:
        """Which fluents can increase and which can decrease in any run from ``values``.

        Remembered for the last ``values`` asked (every search from one state asks again); with a
        ``deadline``, :class:`~flexrr.deadline.OutOfTime` once it has passed.

        Constant increments say it directly. A state-dependent increment
        ``increase f e`` only increases f when e can never be negative: a
        greatest fixpoint finds the fluents that stay non-negative (those that
        start ≥ 0 and whose every effect keeps them so: a non-negative
        increment or assignment, or a decrement by k guarded by ``f ≥ k``).
        """
        key = tuple(values)
        if self._directions is not None and self._directions[0] == key:
            return list(self._directions[1]), list(self._directions[2])
        clock = deadline if deadline is not None else Deadline.none()
        # a fluent a conditional effect changes may move either way (not analysed)
        conditional = {e.target for op in self.operators for ce in op.action.conditional for e in ce.effects}
        nonneg = {f for f, v in enumerate(values) if v >= 0} - conditional

        def nonneg_expr(e: x.NumExpr) -> bool:
            if isinstance(e, x.Linear):
                return e.const >= 0 and all(c >= 0 and f in nonneg for f, c in e.terms)
            if e.op in ("+", "*"):
                return all(nonneg_expr(a) for a in e.args)
            return all(nonneg_expr(a) for a in e.args)  # a quotient of non-negatives (or undefined)

        def guarded(op: Operator, f: int, k: float) -> bool:
            for c in op.modality.preconditions:
                for expr, _ in ge_forms(c):
                    if isinstance(expr, x.Linear) and expr.terms == ((f, 1.0),) and -expr.const >= k:
                        return True
            return False

        changed = True
        while changed:
            changed = False
            for op in clock.ticking(self.operators):
                for e in op.modality.effects:
                    f = e.target
                    if f not in nonneg:
                        continue
                    ok = True
                    if e.op in (EffectOp.INCREASE, EffectOp.ASSIGN, EffectOp.SCALE_UP, EffectOp.SCALE_DOWN):
                        ok = nonneg_expr(e.expr)
                    elif e.op == EffectOp.DECREASE:
                        ok = (
                            isinstance(e.expr, x.Linear)
                            and e.expr.is_constant
                            and (e.expr.const <= 0 or guarded(op, f, e.expr.const))
                        )
                    if not ok:
                        nonneg.discard(f)
                        changed = True
        up, down = self.increment_directions()
        for op in clock.ticking(self.operators):
            for e in op.modality.effects:
                if e.target not in op.complex_targets:
                    continue
                if e.op == EffectOp.INCREASE and nonneg_expr(e.expr):
                    up[e.target] = True
                elif e.op == EffectOp.DECREASE and nonneg_expr(e.expr):
                    down[e.target] = True
                else:
                    up[e.target] = down[e.target] = True
        for f in conditional:
            up[f] = down[f] = True
        self._directions = (key, tuple(up), tuple(down))
        return up, down

    def increment_directions(self) -> tuple[list[bool], list[bool]]:
        """Which fluents some operator raises, and which some operator lowers, by a constant increment."""
        up = [False] * len(self.task.fluents)
        down = [False] * len(self.task.fluents)
        for op in self.operators:
            for f, k in op.increments:
                if k > 0:
                    up[f] = True
                elif k < 0:
                    down[f] = True
        return up, down

    def can_only_decrease(
        self, form: int, up: Sequence[bool] | None = None, down: Sequence[bool] | None = None
    ) -> bool:
        """True when no operator can make the form's expression larger (so once false, always false).

        ``up``/``down`` are the directions of :meth:`directions`; by default the
        conservative ones computed without a start state.
        """
        expr, _ = self.forms[form]
        if not isinstance(expr, x.Linear):
            return False
        up = self.can_increase if up is None else up
        down = self.can_decrease if down is None else down
        return all(not ((w > 0 and up[f]) or (w < 0 and down[f])) for f, w in expr.terms)
