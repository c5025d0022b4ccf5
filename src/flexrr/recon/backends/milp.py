"""MILP ReCon backend: HiGHS, indicator constraints linearised with big-M values from intervals.

One binary per (step, modality) with exactly one chosen per step, one
continuous variable per fluent a step may change. ``chosen → e ≥ 0`` becomes
``e ≥ L·(1 − x)`` where L is the least value of ``e`` over the intervals that
forward interval propagation gives every layer (no arbitrary big constant);
transitions ``chosen → v' = T(v)`` are two such inequalities on ``v' − T(v)``.
HiGHS works to a feasibility tolerance, so conditions are tightened by a
small margin and every answer is re-checked by the simulator upstream.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Sequence
from typing import Any

from flexrr.recon.dmap import STRICT_MARGIN, DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Request
from flexrr.task import expr as x

Interval = tuple[float, float]
# Terms: (column or None for a constant layer-0 value, coefficient); constants folded into the bound.
Terms = list[tuple[int, float]]


def _lin_interval(e: x.Linear, layer: Sequence[Interval]) -> Interval:
    lo = hi = e.const
    for v, c in e.terms:
        a, b = c * layer[v][0], c * layer[v][1]
        lo += min(a, b)
        hi += max(a, b)
    return lo, hi


def _chosen(cols: list[int | None], values: list[float]) -> int:
    """The modality whose binary is set (the largest, to be robust to the solver's tolerance)."""
    if cols[0] is None:
        return 0
    scores = [values[c] if c is not None else 0.0 for c in cols]
    return max(range(len(cols)), key=scores.__getitem__)


class MilpBackend:
    name = "milp"

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer:
        if instance.infeasible is not None:
            return BackendAnswer(
                Answer.INFEASIBLE, conflict=(instance.infeasible,), detail="invariant analysis"
            )
        if not instance.linear or (
            request.objective is not None and not isinstance(request.objective.expr, x.Linear)
        ):
            return BackendAnswer(
                Answer.UNSUPPORTED, detail="non-linear constraints (use the smt or search backend)"
            )
        if any(math.isnan(v) for v in instance.initial):
            return BackendAnswer(
                Answer.UNSUPPORTED, detail="an observed fluent the plan changes is undefined"
            )
        return _Milp(instance, request).run()


def _quiet_highs() -> Any:
    """A Highs object, created with stdout silenced: HiGHS prints a banner on its first construction."""
    import highspy

    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            h = highspy.Highs()  # type: ignore[no-untyped-call]
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return h


class _Milp:
    def __init__(self, inst: DmapInstance, request: Request) -> None:
        import highspy

        self.hs = highspy
        self.h = _quiet_highs()
        self.h.setOptionValue("output_flag", False)
        self.h.setOptionValue("time_limit", max(0.01, request.timeout_s))
        self.h.setOptionValue("mip_rel_gap", 0.0)
        self.inst = inst
        self.request = request
        self.ncols = 0
        self.costs: dict[int, float] = {}
        self.margin = max(1e-6, STRICT_MARGIN * inst.tolerance)

    def col(self, lo: float, hi: float, integer: bool = False) -> int:
        self.h.addVar(lo, hi)
        index = self.ncols
        self.ncols += 1
        if integer:
            self.h.changeColIntegrality(index, self.hs.HighsVarType.kInteger)
        return index

    def row(self, terms: Terms, lo: float, hi: float) -> None:
        import numpy as np

        merged: dict[int, float] = {}
        for c, v in terms:
            merged[c] = merged.get(c, 0.0) + v
        idx = np.array(list(merged), dtype=np.int32)
        val = np.array([merged[c] for c in merged], dtype=np.float64)
        inf = self.h.getInfinity()
        self.h.addRow(-inf if lo == -math.inf else lo, inf if hi == math.inf else hi, len(idx), idx, val)

    def linear(self, e: x.Linear, layer: Sequence[tuple[int | None, float]]) -> tuple[Terms, float]:
        """``e`` over a layer whose entries are a column or a constant: (terms, constant)."""
        terms: Terms = []
        const = e.const
        for v, c in e.terms:
            column, value = layer[v]
            if column is None:
                const += c * value
            else:
                terms.append((column, c))
        return terms, const

    def conditional(self, terms: Terms, const: float, op: str, bounds: Interval, chosen: int | None) -> None:
        """``chosen → terms + const op 0`` (unconditional when ``chosen`` is None)."""
        lo, hi = bounds
        need_ge = op in (">=", ">", "=")
        need_le = op in ("<=", "<", "=")
        # strict comparisons keep a margin (the simulator wants e > tolerance); the others are exact
        ge = self.margin if op == ">" else 0.0
        le = -self.margin if op == "<" else 0.0
        if need_ge:  # terms + const ≥ ge  when chosen
            if chosen is None:
                self.row(terms, ge - const, math.inf)
            elif lo < ge:
                big = ge - lo
                self.row([*terms, (chosen, -big)], ge - const - big, math.inf)
        if need_le:
            if chosen is None:
                self.row(terms, -math.inf, le - const)
            elif hi > le:
                big = hi - le
                self.row([*terms, (chosen, big)], -math.inf, le - const + big)

    def run(self) -> BackendAnswer:
        inst, hs, h = self.inst, self.hs, self.h
        layer: list[tuple[int | None, float]] = [(None, v) for v in inst.initial]
        bounds: list[Interval] = [(v, v) for v in inst.initial]
        xs: list[list[int | None]] = []
        change_cost: list[tuple[int, float]] = []
        fixed_changes = 0
        for k, options in enumerate(inst.choices):
            single = len(options) == 1
            cols: list[int | None] = [None] if single else [self.col(0.0, 1.0, integer=True) for _ in options]
            if not single:
                self.row([(c, 1.0) for c in cols if c is not None], 1.0, 1.0)
            xs.append(cols)
            cur = inst.current[k]
            if single:
                fixed_changes += 0 if cur == 0 else 1
            else:
                for j, c in enumerate(cols):
                    if j != cur and c is not None:
                        change_cost.append((c, 1.0))
            for j, choice in enumerate(options):
                for cond in choice.conditions:
                    assert isinstance(cond.expr, x.Linear)
                    terms, const = self.linear(cond.expr, layer)
                    self.conditional(terms, const, cond.op, _lin_interval(cond.expr, bounds), cols[j])
            touched = sorted({v for choice in options for v, _ in choice.effects})
            if not touched:
                continue
            new_bounds = list(bounds)
            for v in touched:
                lo, hi = math.inf, -math.inf
                for choice in options:
                    e = dict(choice.effects).get(v)
                    a, b = _lin_interval(e, bounds) if isinstance(e, x.Linear) else bounds[v]
                    lo, hi = min(lo, a), max(hi, b)
                new_bounds[v] = (lo, hi)
            new_layer = list(layer)
            for v in touched:
                lo, hi = new_bounds[v]
                new_layer[v] = (self.col(lo, hi), 0.0)
            for j, choice in enumerate(options):
                effects = dict(choice.effects)
                for v in touched:
                    column = new_layer[v][0]
                    assert column is not None
                    e = effects.get(v)
                    if e is None:
                        rhs_terms, rhs_const = self.linear(x.Linear(0.0, ((v, 1.0),)), layer)
                        rhs_bounds = bounds[v]
                    else:
                        assert isinstance(e, x.Linear)
                        rhs_terms, rhs_const = self.linear(e, layer)
                        rhs_bounds = _lin_interval(e, bounds)
                    diff_terms = [(column, 1.0), *((c, -w) for c, w in rhs_terms)]
                    diff_bounds = (new_bounds[v][0] - rhs_bounds[1], new_bounds[v][1] - rhs_bounds[0])
                    self.conditional(diff_terms, -rhs_const, "=", diff_bounds, cols[j])
            layer, bounds = new_layer, new_bounds
        for cond in inst.goal:
            assert isinstance(cond.expr, x.Linear)
            terms, const = self.linear(cond.expr, layer)
            self.conditional(terms, const, cond.op, _lin_interval(cond.expr, bounds), None)

        request = self.request
        objective_terms: Terms = []
        objective_const = 0.0
        sense = 1.0
        if request.objective is not None:
            assert isinstance(request.objective.expr, x.Linear)
            objective_terms, objective_const = self.linear(request.objective.expr, layer)
            sense = 1.0 if request.objective.direction == "minimize" else -1.0
        phase_one = (
            objective_terms
            if request.objective is not None
            else (change_cost if request.minimal_change else [])
        )
        for c, w in phase_one:
            h.changeColCost(c, sense * w if request.objective is not None else w)
        h.changeObjectiveSense(hs.ObjSense.kMinimize)
        h.run()
        status = h.getModelStatus()
        if status == hs.HighsModelStatus.kInfeasible:
            return BackendAnswer(Answer.INFEASIBLE, detail="MILP infeasible")
        solution = h.getSolution()
        has_solution = h.getInfo().primal_solution_status == 2
        if not has_solution:
            return BackendAnswer(Answer.TIMEOUT, detail=h.modelStatusToString(status))
        optimal = status == hs.HighsModelStatus.kOptimal
        values = list(solution.col_value)
        value = None
        if request.objective is not None:
            value = objective_const + sum(w * values[c] for c, w in objective_terms)
        assignment = tuple(_chosen(cols, values) for cols in xs)
        want_optimum = request.minimal_change or request.objective is not None
        return BackendAnswer(
            Answer.RECONFIGURED,
            assignment,
            optimal if want_optimum else None,
            value,
            detail=h.modelStatusToString(status),
        )
