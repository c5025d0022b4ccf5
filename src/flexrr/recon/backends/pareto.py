"""Layer-by-layer dynamic programming over modalities with Pareto dominance (used by the search backend).

Each variable gets a direction from how the rest of the plan reads it: *up*
when every condition that reads it (as a ≥-form) and every effect that
carries it into a variable with a direction agree that more is better,
*down* when they agree that less is, *exact* when they disagree (an ``=``
goal, say), *free* when nothing reads it. Because the transitions and
conditions are then monotone in those directions, a partial assignment whose
values are at least as good in every direction, with no more changed
modalities, can always do what a dominated one can: the dominated one is
dropped. What remains per layer is a Pareto front; the last layer's best
label is an exact answer, and an empty front is a proof of infeasibility.

Labels carry their history as a linked list; the fronts are capped, and the
caller falls back to depth-first search when a front would exceed the cap.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

from flexrr.recon.dmap import DmapInstance
from flexrr.task import expr as x

UP, DOWN, EXACT, FREE = 1, -1, 0, 2


class TooLarge(Exception):
    """A Pareto front outgrew the cap: use another algorithm."""


class OutOfTime(Exception):
    pass


def _linear_weights(e: x.NumExpr) -> dict[int, float] | None:
    return dict(e.terms) if isinstance(e, x.Linear) else None


def directions(inst: DmapInstance, objective: tuple[x.Linear, float] | None = None) -> list[int]:
    """The direction of every variable (see the module docstring)."""
    n = len(inst.variables)
    votes: list[set[int]] = [set() for _ in range(n)]

    def vote_form(e: x.NumExpr, ops: Sequence[str]) -> None:
        weights = _linear_weights(e)
        if weights is None:
            for v in e.fluents():
                votes[v].add(EXACT)
            return
        for op in ops:
            for v, w in weights.items():
                if op == "=":
                    votes[v].add(EXACT)
                elif w != 0:
                    sign = 1 if w > 0 else -1
                    votes[v].add(sign if op in (">=", ">") else -sign)

    for cond in inst.goal:
        vote_form(cond.expr, [cond.op])
    for options in inst.choices:
        for choice in options:
            for cond in choice.conditions:
                vote_form(cond.expr, [cond.op])
    if objective is not None:
        expr, sign = objective  # sign +1: larger is better
        for v, w in expr.terms:
            if w != 0:
                votes[v].add(1 if (w > 0) == (sign > 0) else -1)
    # effects: v feeds u' = Σ c·v: v inherits u's direction (times the sign of c); iterate to a fixpoint
    result = [FREE] * n
    for _ in range(n + 2):
        for v in range(n):
            vs = votes[v]
            result[v] = FREE if not vs else (next(iter(vs)) if len(vs) == 1 else EXACT)
        changed = False
        for options in inst.choices:
            for choice in options:
                for u, e in choice.effects:
                    du = result[u]
                    weights = _linear_weights(e)
                    sources = e.fluents()
                    for v in sources:
                        if weights is None or du == EXACT:
                            new = EXACT
                        elif du == FREE:
                            continue
                        else:
                            c = weights.get(v, 0.0)
                            if c == 0:
                                continue
                            new = du if c > 0 else -du
                        if new not in votes[v]:
                            votes[v].add(new)
                            changed = True
        if not changed:
            break
    return [FREE if not vs else (next(iter(vs)) if len(vs) == 1 else EXACT) for vs in votes]


@dataclass(frozen=True, slots=True)
class _Label:
    values: tuple[float, ...]
    changes: int
    choice: int
    parent: _Label | None


def _dominates(a: _Label, b: _Label, dirs: Sequence[int], keyed: Sequence[int], tol: float) -> bool:
    if a.changes > b.changes:
        return False
    av, bv = a.values, b.values
    for v in keyed:
        d = dirs[v]
        if d == UP:
            if av[v] < bv[v] - tol:
                return False
        elif d == DOWN and av[v] > bv[v] + tol:
            return False
    return True


def solve(
    inst: DmapInstance, *, fewest: bool, deadline: float, cap: int = 1500, prune: object = None
) -> tuple[tuple[int, ...] | None, int]:
    """The fewest-change (or any) assignment by dynamic programming; (None, labels) when none exists.

    ``prune(k, values, changes_left)`` may cut labels that provably cannot
    reach the goal (the search backend's interval bounds). Raises
    :class:`TooLarge` past ``cap`` labels in a layer, :class:`OutOfTime` past
    ``deadline``.
    """
    tol = inst.tolerance
    dirs = directions(inst)
    exact = [v for v, d in enumerate(dirs) if d == EXACT]
    ordered = [v for v, d in enumerate(dirs) if d in (UP, DOWN)]
    front: list[_Label] = [_Label(tuple(inst.initial), 0, -1, None)]
    total = 0
    for k, options in enumerate(inst.choices):
        if time.perf_counter() > deadline:
            raise OutOfTime
        current = inst.current[k]
        groups: dict[tuple[float, ...], list[_Label]] = {}
        for label in front:
            if time.perf_counter() > deadline:
                raise OutOfTime
            values = label.values
            for j, choice in enumerate(options):
                if not all(c.holds(values, tol) for c in choice.conditions):
                    continue
                if choice.effects:
                    new = list(values)
                    for var, e in choice.effects:
                        new[var] = e.evaluate(values)
                    child_values = tuple(new)
                else:
                    child_values = values
                key: tuple[float, ...]
                if any(math.isnan(child_values[v]) for v in ordered):
                    key = (math.nan,)  # never merged with anything
                else:
                    key = tuple(child_values[v] for v in exact)
                child = _Label(child_values, label.changes + (0 if j == current else 1), j, label)
                if prune is not None and prune(k + 1, child_values, None):  # type: ignore[operator]
                    continue
                bucket = groups.setdefault(key, [])
                if any(_dominates(other, child, dirs, ordered, tol) for other in bucket):
                    continue
                bucket[:] = [other for other in bucket if not _dominates(child, other, dirs, ordered, tol)]
                bucket.append(child)
                if len(bucket) > cap:
                    raise TooLarge
        front = [label for bucket in groups.values() for label in bucket]
        total += len(front)
        if len(front) > cap:
            raise TooLarge
        if not front:
            return None, total
    finals = [label for label in front if all(c.holds(label.values, tol) for c in inst.goal)]
    if not finals:
        return None, total
    best = min(finals, key=lambda lab: lab.changes) if fewest else finals[0]
    path: list[int] = []
    node: _Label | None = best
    while node is not None and node.parent is not None:
        path.append(node.choice)
        node = node.parent
    return tuple(reversed(path)), total
