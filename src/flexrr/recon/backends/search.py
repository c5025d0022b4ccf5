"""Native ReCon backend: depth-first search over modalities with forward simulation.

Each node is a layer's numeric state; children are the step's modalities,
the plan's own modality first (the cheapest change). Three prunings:

* interval bounds: for every suffix, the least and greatest change that the
  remaining steps can still make to each variable (exact for constant
  increments, unbounded otherwise) bound the final values, and a goal
  condition those bounds cannot satisfy cuts the branch;
* branch and bound on the number of changed modalities (fewest-changes
  mode) or on the objective's bound (optimisation mode);
* a memo of (layer, values) that failed with at least the same budget.

The search is exhaustive, so "no solution" is a proof (thesis Theorem 1's
premise: the propositional part is untouched).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

from flexrr.recon.dmap import Choice, DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Request
from flexrr.task import expr as x

INF = math.inf


class _Timeout(Exception):
    pass


def _lin_interval(e: x.Linear, layer: Sequence[tuple[float, float]]) -> tuple[float, float]:
    lo = hi = e.const
    for v, c in e.terms:
        a, b = c * layer[v][0], c * layer[v][1]
        if math.isnan(a) or math.isnan(b):
            return (-INF, INF)
        lo += min(a, b)
        hi += max(a, b)
    return lo, hi


def _layers(inst: DmapInstance) -> list[list[tuple[float, float]]]:
    """Forward interval propagation: every value variable v can take in layer k, over all choices."""
    layer = [(v, v) for v in inst.initial]
    layers = [layer]
    for options in inst.choices:
        nxt = list(layer)
        touched = {v for choice in options for v, _ in choice.effects}
        for v in touched:
            lo, hi = INF, -INF
            for choice in options:
                e = dict(choice.effects).get(v)
                if e is None:
                    a, b = layer[v]
                elif isinstance(e, x.Linear):
                    a, b = _lin_interval(e, layer)
                else:
                    a, b = -INF, INF
                lo, hi = min(lo, a), max(hi, b)
            nxt[v] = (lo, hi) if lo <= hi else (-INF, INF)
        layers.append(nxt)
        layer = nxt
    return layers


def _delta(choice: Choice, v: int) -> x.NumExpr:
    """The change the choice makes to variable v, as an expression over the layer before."""
    e = dict(choice.effects).get(v)
    if e is None:
        return x.Linear(0.0)
    return x.add(e, x.Linear(0.0, ((v, -1.0),)))


def _gain_bounds(
    inst: DmapInstance, layers: list[list[tuple[float, float]]], weights: dict[int, float]
) -> tuple[list[float], list[float]]:
    """For ``Σ wᵥ·vᵥ``: per step, the most the plan's own choice can add, and the most any other can add beyond it."""
    current: list[float] = []
    extra: list[float] = []
    for k, options in enumerate(inst.choices):
        uppers = []
        for choice in options:
            total = x.Linear(0.0)
            linear = True
            for v, w in weights.items():
                d = _delta(choice, v)
                if not isinstance(d, x.Linear):
                    linear = False
                    break
                total = total.plus(d.scaled(w))
            uppers.append(_lin_interval(total, layers[k])[1] if linear else INF)
        cur = inst.current[k]
        base = uppers[cur] if cur >= 0 else max(uppers, default=0.0)
        current.append(base)
        extra.append(max(0.0, max(uppers, default=0.0) - base) if uppers else 0.0)
    return current, extra


class _Bound:
    """An upper bound on a linear form at the last layer, from layer k with at most d more changes.

    The plan's own choices contribute at most ``current[t]`` each; a change at
    step t adds at most ``extra[t]`` more; with d changes, the d largest extras
    of the remaining steps. Sound because the layers' intervals contain every
    reachable value.
    """

    def __init__(self, expr: x.Linear, current: list[float], extra: list[float]) -> None:
        self.expr = expr
        n = len(current)
        self.suffix = [0.0] * (n + 1)
        for t in range(n - 1, -1, -1):
            self.suffix[t] = self.suffix[t + 1] + current[t]
        # top[k][d]: sum of the d largest extras among steps k..
        self.top: list[list[float]] = []
        for k in range(n + 1):
            gains = sorted(extra[k:], reverse=True)
            sums = [0.0]
            for g in gains:
                sums.append(sums[-1] + g)
            self.top.append(sums)

    def upper(self, k: int, values: Sequence[float], changes_left: int) -> float:
        top = self.top[k]
        d = min(max(changes_left, 0), len(top) - 1)
        return self.expr.evaluate(values) + self.suffix[k] + top[d]


def _suffix_bounds(
    inst: DmapInstance, layers: list[list[tuple[float, float]]]
) -> list[list[tuple[float, float]]]:
    """``bounds[k][v]``: least and greatest total change of variable v over steps k.. (from the layer intervals)."""
    nvars = len(inst.variables)
    bounds = [[(0.0, 0.0)] * nvars for _ in range(inst.steps + 1)]
    for k in range(inst.steps - 1, -1, -1):
        row = list(bounds[k + 1])
        touched = {v for choice in inst.choices[k] for v, _ in choice.effects}
        for v in touched:
            lo_step, hi_step = INF, -INF
            for choice in inst.choices[k]:
                d = _delta(choice, v)
                a, b = _lin_interval(d, layers[k]) if isinstance(d, x.Linear) else (-INF, INF)
                lo_step, hi_step = min(lo_step, a), max(hi_step, b)
            lo, hi = row[v]
            row[v] = (lo + lo_step, hi + hi_step)
        bounds[k] = row
    return bounds


def _interval(e: x.Linear, values: Sequence[float], bounds: list[tuple[float, float]]) -> tuple[float, float]:
    lo = hi = e.const
    for v, c in e.terms:
        a = values[v] + bounds[v][0]
        b = values[v] + bounds[v][1]
        p, q = c * a, c * b
        if math.isnan(p) or math.isnan(q):
            return (-INF, INF)
        lo += min(p, q)
        hi += max(p, q)
    return lo, hi


def _possible(op: str, lo: float, hi: float, tol: float) -> bool:
    if op == ">=":
        return hi >= -tol
    if op == ">":
        return hi > tol
    if op == "<=":
        return lo <= tol
    if op == "<":
        return lo < -tol
    return lo <= tol and hi >= -tol


class SearchBackend:
    name = "search"

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer:
        if instance.infeasible is not None:
            return BackendAnswer(
                Answer.INFEASIBLE, conflict=(instance.infeasible,), detail="invariant analysis"
            )
        return _Search(instance, request).run()


class _Search:
    def __init__(self, inst: DmapInstance, request: Request) -> None:
        self.inst = inst
        self.request = request
        self.tol = inst.tolerance
        layers = _layers(inst)
        self.bounds = _suffix_bounds(inst, layers)
        # goal conditions as upper bounds of ≥-forms (e ≥ 0 / e > 0): prune when even the best falls short
        self.goal_bounds: list[tuple[_Bound, bool]] = []
        for c in inst.goal:
            if not isinstance(c.expr, x.Linear):
                continue
            forms = {
                ">=": [(1.0, False)],
                ">": [(1.0, True)],
                "<=": [(-1.0, False)],
                "<": [(-1.0, True)],
                "=": [(1.0, False), (-1.0, False)],
            }[c.op]
            for sign, strict in forms:
                expr = c.expr.scaled(sign)
                current, extra = _gain_bounds(inst, layers, dict(expr.terms))
                self.goal_bounds.append((_Bound(expr, current, extra), strict))
        self.deadline = time.perf_counter() + request.timeout_s
        self.nodes = 0
        self.goal_linear = [(c.expr, c.op) for c in inst.goal if isinstance(c.expr, x.Linear)]
        objective = request.objective
        self.objective: x.Linear | None = None
        self.sign = 1.0
        if objective is not None:
            if not isinstance(objective.expr, x.Linear):
                raise ValueError("the search backend optimises linear objectives only")
            self.objective = objective.expr
            self.sign = 1.0 if objective.direction == "minimize" else -1.0
        self.mode = "objective" if objective is not None else ("fewest" if request.minimal_change else "any")
        self.best: tuple[int, ...] | None = None
        self.best_changes = inst.steps + 1
        self.best_value = INF  # sign-adjusted objective (always minimised)
        self.memo: dict[tuple[int, tuple[float, ...]], int] = {}
        self.path: list[int] = []
        # order: the plan's modality first, then the others
        self.orders = [
            ([c] if c >= 0 else []) + [j for j in range(len(options)) if j != c]
            for options, c in zip(inst.choices, inst.current, strict=True)
        ]

    def run(self) -> BackendAnswer:
        try:
            self.dfs(0, tuple(self.inst.initial), 0)
            finished = True
        except _Timeout:
            finished = False
        except _Found:
            finished = True
        if self.best is None:
            status = Answer.INFEASIBLE if finished else Answer.TIMEOUT
            return BackendAnswer(status, nodes=self.nodes, detail="exhaustive search" if finished else "")
        optimal: bool | None = None if self.mode == "any" else finished
        value = None
        if self.objective is not None:
            value = self.sign * self.best_value
        return BackendAnswer(Answer.RECONFIGURED, self.best, optimal, value, nodes=self.nodes)

    # ------------------------------------------------------------ search
    def prune_goal(self, k: int, values: tuple[float, ...], changes_left: int | None = None) -> bool:
        left = self.inst.steps if changes_left is None else changes_left
        for bound, strict in self.goal_bounds:
            best = bound.upper(k, values, left)
            if best < -self.tol or (strict and best <= self.tol):
                return True
        bounds = self.bounds[k]
        for e, op in self.goal_linear:
            lo, hi = _interval(e, values, bounds)
            if not _possible(op, lo, hi, self.tol):
                return True
        if self.objective is not None and self.best is not None:
            lo, hi = _interval(self.objective, values, bounds)
            objective_bound = lo if self.sign > 0 else -hi
            if objective_bound > self.best_value + 1e-9 * max(1.0, abs(self.best_value)):
                return True
        return False

    def budget(self, changes: int) -> int:
        """How many more changes a completion may make and still be worth finding."""
        if self.mode == "fewest":
            return self.best_changes - 1 - changes
        if self.mode == "objective":
            return self.inst.steps
        return self.inst.steps

    def dfs(self, k: int, values: tuple[float, ...], changes: int) -> None:
        self.nodes += 1
        if self.nodes & 1023 == 0 and time.perf_counter() > self.deadline:
            raise _Timeout
        budget = self.budget(changes)
        if budget < 0:
            return
        inst = self.inst
        if k == inst.steps:
            for cond in inst.goal:
                if not cond.holds(values, self.tol):
                    return
            self.record(values, changes)
            return
        key = (k, values)
        seen = self.memo.get(key)
        if seen is not None and seen >= budget and self.mode != "objective":
            return
        if self.prune_goal(k, values):
            self.memo[key] = inst.steps
            return
        if self.mode == "fewest" and self.prune_goal(k, values, budget):
            self.memo[key] = max(budget, self.memo.get(key, -1))
            return
        options = inst.choices[k]
        current = inst.current[k]
        found_before = self.best
        for j in self.orders[k]:
            cost = 0 if j == current else 1
            if self.budget(changes) - cost < 0:
                continue
            choice = options[j]
            ok = True
            for cond in choice.conditions:
                if not cond.holds(values, self.tol):
                    ok = False
                    break
            if not ok:
                continue
            if choice.effects:
                new = list(values)
                for var, e in choice.effects:
                    new[var] = e.evaluate(values)
                child = tuple(new)
            else:
                child = values
            self.path.append(j)
            self.dfs(k + 1, child, changes + cost)
            self.path.pop()
        if self.best is found_before:
            self.memo[key] = max(budget, self.memo.get(key, -1))

    def record(self, values: tuple[float, ...], changes: int) -> None:
        if self.mode == "objective":
            assert self.objective is not None
            value = self.sign * self.objective.evaluate(values)
            better = value < self.best_value - 1e-9 * max(1.0, abs(self.best_value)) or (
                abs(value - self.best_value) <= 1e-9 * max(1.0, abs(self.best_value))
                and changes < self.best_changes
            )
            if self.best is None or better:
                self.best, self.best_value, self.best_changes = tuple(self.path), value, changes
            return
        if self.best is None or changes < self.best_changes:
            self.best, self.best_changes = tuple(self.path), changes
        if self.mode == "any" or changes == 0:
            raise _Found


class _Found(Exception):
    pass
