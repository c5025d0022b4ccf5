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
import sys
import time
from collections.abc import Sequence

from flexrr.recon.dmap import DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Request
from flexrr.task import expr as x

INF = math.inf


class _Timeout(Exception):
    pass


def _suffix_bounds(inst: DmapInstance) -> list[list[tuple[float, float]]]:
    """``bounds[k][v]``: least and greatest total change of variable v over steps k.. (±inf if unknown)."""
    nvars = len(inst.variables)
    bounds = [[(0.0, 0.0)] * nvars for _ in range(inst.steps + 1)]
    for k in range(inst.steps - 1, -1, -1):
        row = list(bounds[k + 1])
        for v in range(nvars):
            lo_step, hi_step = INF, -INF
            for choice in inst.choices[k]:
                delta: tuple[float, float] = (0.0, 0.0)
                for var, e in choice.effects:
                    if var != v:
                        continue
                    if isinstance(e, x.Linear) and e.terms == ((v, 1.0),):
                        delta = (e.const, e.const)
                    else:
                        delta = (-INF, INF)
                lo_step, hi_step = min(lo_step, delta[0]), max(hi_step, delta[1])
            if lo_step == INF:  # no choice: the instance is infeasible anyway
                lo_step = hi_step = 0.0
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
    """The search, within the request's time budget and, optionally, a budget of nodes.

    With ``node_limit`` the search gives up (a ``TIMEOUT``, with the best
    assignment found so far if any) after about that many nodes, whatever the
    machine's load: the ``auto`` backend uses it to try the search first.
    """

    name = "search"

    def __init__(self, node_limit: int | None = None) -> None:
        self.node_limit = node_limit

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer:
        if instance.infeasible is not None:
            return BackendAnswer(
                Answer.INFEASIBLE, conflict=(instance.infeasible,), detail="invariant analysis"
            )
        return _Search(instance, request, self.node_limit).run()


class _Search:
    def __init__(self, inst: DmapInstance, request: Request, node_limit: int | None = None) -> None:
        self.inst = inst
        self.node_limit = node_limit if node_limit is not None else sys.maxsize
        self.request = request
        self.tol = inst.tolerance
        self.bounds = _suffix_bounds(inst)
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
            detail = "exhaustive search" if finished else f"gave up after {self.nodes} nodes"
            return BackendAnswer(status, nodes=self.nodes, detail=detail)
        optimal: bool | None = None if self.mode == "any" else finished
        value = None
        if self.objective is not None:
            value = self.sign * self.best_value
        return BackendAnswer(Answer.RECONFIGURED, self.best, optimal, value, nodes=self.nodes)

    # ------------------------------------------------------------ search
    def prune_goal(self, k: int, values: tuple[float, ...]) -> bool:
        bounds = self.bounds[k]
        for e, op in self.goal_linear:
            lo, hi = _interval(e, values, bounds)
            if not _possible(op, lo, hi, self.tol):
                return True
        if self.objective is not None and self.best is not None:
            lo, hi = _interval(self.objective, values, bounds)
            bound = lo if self.sign > 0 else -hi
            if bound > self.best_value + 1e-9 * max(1.0, abs(self.best_value)):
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
        if self.nodes & 255 == 0 and (time.perf_counter() > self.deadline or self.nodes >= self.node_limit):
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
