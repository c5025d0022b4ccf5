"""MILP ReCon backend: HiGHS on an exact linearisation of the DMAP with few big constants.

Columns: a binary ``x(k, j)`` for each modality j of a step k that has a
choice (exactly one per step). Layer 0 is the observation (constants); in
every later layer a variable is an affine form over the columns, which gets
a continuous state column of its own only when it grows past MAX_FORM terms.
Intervals of forms are exact per step (one binary of a step is 1).

* **Transitions.** At step k every modality j gives a variable v a new value
  ``F_j = a_j + L_j``, affine over the layer before (``a_j`` its constant, ``L_j``
  its linear part). With ``L_r`` the most common linear part,
  ``v' = L_r + Σ_j a_j·x_j + Σ_{L_j ≠ L_r} w_j``, where ``w_j = x_j·(L_j − L_r)``
  is linearised exactly (``x_j`` is binary) by McCormick inequalities over the
  interval of ``L_j − L_r``. A constant increment (every ``L_j = v``) needs no
  auxiliary column and no big constant, so the LP relaxation of a resource
  budget is the multiple-choice knapsack's; the Rover's ``comm``, whose cost
  is proportional to the stored data, gets one product column per channel.
* **Conditions.** ``x_j → e ≥ 0`` becomes ``e ≥ lo·(1 − x_j)``, lo the least value
  of e over the intervals of the layer's columns (forward interval
  propagation: no arbitrary big constant); a condition the intervals decide
  fixes ``x_j`` at once.
* **Exactness.** Every assignment HiGHS returns is simulated in floating point
  (the predictor's semantics and tolerance). One that fails there only
  through the solver's tolerances is excluded by a no-good cut and the MILP
  solved again, so an infeasibility or an optimum is never the artefact of a
  tolerance.

Fewest changes minimise ``Σ x(k, j)`` over the modalities other than the
plan's; an objective is minimised first, then the changes under its optimum.

HiGHS is the ``[milp]`` extra (``pip install 'flexrr[milp]'``): without it the
backend answers ``UNSUPPORTED`` with :data:`MISSING` (:func:`available` tells
beforehand, without importing HiGHS).
"""

from __future__ import annotations

import math
import os
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from flexrr.deadline import Deadline, OutOfTime
from flexrr.recon.backends.solvers import is_installed, solver_modules
from flexrr.recon.dmap import STRICT_MARGIN, DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Request, proven_by_invariants
from flexrr.task import expr as x

Interval = tuple[float, float]
#: An affine form over the MILP's columns: (constant, {column: coefficient}).
Form = tuple[float, dict[int, float]]
INF = math.inf
#: At most this many no-good cuts for assignments that only the solver's tolerances made feasible.
MAX_CUTS = 50
#: A variable's form enters the next layer as it is up to this many columns, as a state column beyond.
#: Short forms keep HiGHS's domain propagation off long chains of equalities (5-10x faster on the
#: Rover suite than a state column per layer); the cap keeps the rows sparse on long plans.
MAX_FORM = 20


#: What the backend answers when HiGHS is not installed.
MISSING = "HiGHS is not installed: pip install 'flexrr[milp]'"


class _Unsupported(Exception):
    pass


def available() -> bool:
    """Whether HiGHS (the ``[milp]`` extra) can be imported; found, not imported."""
    return is_installed("highspy")


class MilpBackend:
    name = "milp"
    bounds_changes = True

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer:
        if (proof := proven_by_invariants(instance)) is not None:
            return proof
        if not instance.linear or (
            request.objective is not None and not isinstance(request.objective.expr, x.Linear)
        ):
            return BackendAnswer(
                Answer.UNSUPPORTED, detail="non-linear constraints (use the smt or search backend)"
            )
        if instance.reads_undefined():
            return BackendAnswer(
                Answer.UNSUPPORTED, detail="an observed fluent the plan changes is undefined"
            )
        if not available():
            return BackendAnswer(Answer.UNSUPPORTED, detail=MISSING)
        deadline = request.deadline
        try:
            model = _build(instance, request)
        except _Unsupported as exc:
            return BackendAnswer(Answer.UNSUPPORTED, detail=str(exc))
        except OutOfTime:
            return BackendAnswer(Answer.TIMEOUT, detail="the budget ran out while building the MILP")
        if model.infeasible is not None:
            return BackendAnswer(
                Answer.INFEASIBLE, conflict=(model.infeasible,), detail="interval propagation"
            )
        try:
            solver_modules(("numpy", "highspy"), deadline)
        except OutOfTime:
            return BackendAnswer(Answer.TIMEOUT, detail="too little time left to load HiGHS")
        return _Solver(instance, request, model, deadline).run()


# ---------------------------------------------------------------- the model


@dataclass
class _Model:
    """A MILP in row-wise arrays, with what is needed to read an assignment back."""

    lower: list[float] = field(default_factory=list)
    upper: list[float] = field(default_factory=list)
    integer: list[int] = field(default_factory=list)
    row_lower: list[float] = field(default_factory=list)
    row_upper: list[float] = field(default_factory=list)
    starts: list[int] = field(default_factory=lambda: [0])
    index: list[int] = field(default_factory=list)
    value: list[float] = field(default_factory=list)
    choice_columns: list[list[int | None]] = field(default_factory=list)
    change_cost: dict[int, float] = field(default_factory=dict)
    fixed_changes: int = 0
    objective: Form = field(default_factory=lambda: (0.0, {}))
    infeasible: str | None = None
    groups: list[list[int]] = field(default_factory=list)
    group_of: dict[int, int] = field(default_factory=dict)

    def col(self, lo: float, hi: float, integer: bool = False) -> int:
        self.lower.append(lo)
        self.upper.append(hi)
        if integer:
            self.integer.append(len(self.lower) - 1)
        return len(self.lower) - 1

    def row(self, terms: dict[int, float], lo: float, hi: float) -> None:
        for c, v in terms.items():
            if v != 0.0:
                self.index.append(c)
                self.value.append(v)
        self.row_lower.append(lo)
        self.row_upper.append(hi)
        self.starts.append(len(self.index))

    def interval(self, form: Form) -> Interval:
        """The range of ``form`` over the columns' bounds, exact for the binaries of a step (one is 1)."""
        lo = hi = form[0]
        groups: dict[int, dict[int, float]] = {}
        for c, v in form[1].items():
            g = self.group_of.get(c)
            if g is not None:
                groups.setdefault(g, {})[c] = v
                continue
            a, b = v * self.lower[c], v * self.upper[c]
            if a > b:
                a, b = b, a
            lo += a
            hi += b
        for g, coefs in groups.items():
            possible = [coefs.get(c, 0.0) for c in self.groups[g] if self.upper[c] > 0.0]
            if not possible:  # no modality of the step can run: the model is infeasible anyway
                continue
            lo += min(possible)
            hi += max(possible)
        return lo, hi

    def choice(self, count: int) -> list[int]:
        """The binaries of a step with ``count`` modalities, exactly one of which is 1."""
        cols = [self.col(0.0, 1.0, integer=True) for _ in range(count)]
        g = len(self.groups)
        self.groups.append(cols)
        for c in cols:
            self.group_of[c] = g
        self.row(dict.fromkeys(cols, 1.0), 1.0, 1.0)
        return cols


def _affine(e: x.NumExpr, layer: Sequence[Form]) -> Form:
    """``e`` (linear over the instance's variables) as a form over the columns of a layer."""
    if not isinstance(e, x.Linear):
        raise _Unsupported("non-linear constraints (use the smt or search backend)")
    const = e.const
    acc: dict[int, float] = {}
    for v, c in e.terms:
        fc, fterms = layer[v]
        const += c * fc
        for col, w in fterms.items():
            acc[col] = acc.get(col, 0.0) + c * w
    if not math.isfinite(const) or not all(math.isfinite(w) for w in acc.values()):
        raise _Unsupported("an expression is undefined or infinite (use the smt or search backend)")
    return const, {c: w for c, w in acc.items() if w != 0.0}


class _Builder:
    def __init__(self, inst: DmapInstance, request: Request) -> None:
        self.inst = inst
        self.request = request
        self.model = _Model()
        self.tol = inst.tolerance
        self.margin = STRICT_MARGIN * inst.tolerance

    def build(self) -> _Model:
        inst, model = self.inst, self.model
        layer: list[Form] = [(v, {}) for v in inst.defined_initial]
        for k, options in enumerate(inst.choices):
            self.request.deadline.check()
            cols: list[int | None] = [None] if len(options) == 1 else list(model.choice(len(options)))
            model.choice_columns.append(cols)
            self.costs(k, cols)
            for choice, col in zip(options, cols, strict=True):
                for cond in choice.conditions:
                    if not self.conditional(_affine(cond.expr, layer), cond.op, col):
                        if col is None:
                            model.infeasible = (
                                f"step {inst.start + k} @{choice.name}: {cond.text} cannot hold"
                            )
                            return model
                        model.upper[col] = 0.0  # the modality cannot run in this layer
                        break
            effects = [dict(choice.effects) for choice in options]
            touched = sorted({v for eff in effects for v in eff})
            new_layer = list(layer)
            for v in touched:
                identity = x.Linear(0.0, ((v, 1.0),))
                forms = [_affine(eff.get(v, identity), layer) for eff in effects]
                new_layer[v] = self.transition(forms, cols)
            layer = new_layer
        for cond in inst.goal:
            if not self.conditional(_affine(cond.expr, layer), cond.op, None):
                model.infeasible = f"goal: {cond.text} cannot hold"
                return model
        if self.request.objective is not None:
            model.objective = _affine(self.request.objective.expr, layer)
        return model

    def costs(self, k: int, cols: list[int | None]) -> None:
        current = self.inst.current[k]
        if cols == [None]:
            self.model.fixed_changes += 0 if current == 0 else 1
            return
        for j, c in enumerate(cols):
            if j != current and c is not None:
                self.model.change_cost[c] = 1.0

    def conditional(self, form: Form, op: str, chosen: int | None) -> bool:
        """Add ``chosen → form op 0`` (unconditional when ``chosen`` is None); False if it cannot hold."""
        const, terms = form
        if not terms:
            return x.compare(const, op, self.tol)
        lo, hi = self.model.interval(form)
        if op in (">=", ">", "="):
            ge = self.margin if op == ">" else 0.0
            if hi < ge - self.tol:
                return False
            if lo < ge:
                if chosen is None:
                    self.model.row(terms, ge - const, INF)
                else:
                    big = ge - lo
                    self.model.row({**terms, chosen: -big}, ge - const - big, INF)
        if op in ("<=", "<", "="):
            le = -self.margin if op == "<" else 0.0
            if lo > le + self.tol:
                return False
            if hi > le:
                if chosen is None:
                    self.model.row(terms, -INF, le - const)
                else:
                    big = hi - le
                    self.model.row({**terms, chosen: big}, -INF, le - const + big)
        return True

    def transition(self, forms: list[Form], cols: list[int | None]) -> Form:
        """The layer's new form of a variable that modality j sets to ``forms[j]``."""
        model = self.model
        if len(forms) == 1:
            return self.state(forms[0], model.interval(forms[0]))
        intervals = [model.interval(f) for f in forms]
        hull = (min(i[0] for i in intervals), max(i[1] for i in intervals))
        keys = [tuple(sorted(f[1].items())) for f in forms]
        reference = Counter(keys).most_common(1)[0][0]
        terms: dict[int, float] = dict(reference)
        for (const, linear), key, col in zip(forms, keys, cols, strict=True):
            assert col is not None
            terms[col] = terms.get(col, 0.0) + const
            if key == reference:
                continue
            diff = dict(linear)
            for c, w in reference:
                diff[c] = diff.get(c, 0.0) - w
            diff = {c: w for c, w in diff.items() if w != 0.0}
            if not diff:
                continue
            lo, hi = model.interval((0.0, diff))
            w = model.col(min(0.0, lo), max(0.0, hi))
            negated = {c: -v for c, v in diff.items()}
            model.row({w: 1.0, col: -hi}, -INF, 0.0)  # w ≤ hi·x
            model.row({w: 1.0, col: -lo}, 0.0, INF)  # w ≥ lo·x
            model.row({w: 1.0, **negated, col: -lo}, -INF, -lo)  # w ≤ D − lo·(1 − x)
            model.row({w: 1.0, **negated, col: -hi}, -hi, INF)  # w ≥ D − hi·(1 − x)
            terms[w] = terms.get(w, 0.0) + 1.0
        return self.state((0.0, terms), hull)

    def state(self, form: Form, hull: Interval) -> Form:
        """A form as it enters a layer: a constant, an existing column, or a new state column."""
        const, terms = form
        terms = {c: w for c, w in terms.items() if w != 0.0}
        if not terms:
            return const, {}
        if const == 0.0 and len(terms) == 1 and next(iter(terms.values())) == 1.0:
            return form
        if len(terms) <= MAX_FORM:
            return const, terms
        lo, hi = self.model.interval((const, terms))
        s = self.model.col(max(lo, hull[0]), min(hi, hull[1]))
        self.model.row({s: 1.0, **{c: -w for c, w in terms.items()}}, const, const)
        return 0.0, {s: 1.0}


def _build(inst: DmapInstance, request: Request) -> _Model:
    return _Builder(inst, request).build()


# ---------------------------------------------------------------- solving

_HIGHS: Any = None


def _highs() -> Any:
    """One HiGHS object per process, created with stdout silenced (HiGHS prints a banner on creation)."""
    global _HIGHS
    if _HIGHS is None:
        import highspy

        sys.stdout.flush()
        saved = os.dup(1)
        try:
            with open(os.devnull, "w") as devnull:
                os.dup2(devnull.fileno(), 1)
                _HIGHS = highspy.Highs()  # type: ignore[no-untyped-call]
        finally:
            os.dup2(saved, 1)
            os.close(saved)
    return _HIGHS


class _Solver:
    def __init__(self, inst: DmapInstance, request: Request, model: _Model, deadline: Deadline) -> None:
        import highspy
        import numpy as np

        self.hs = highspy
        self.np = np
        self.inst = inst
        self.request = request
        self.model = model
        self.deadline = deadline
        self.h = _highs()
        self.h.clearModel()
        self.h.setOptionValue("output_flag", False)
        self.h.setOptionValue("mip_rel_gap", 0.0)
        self.h.setOptionValue("mip_feasibility_tolerance", 1e-9)
        self.h.setOptionValue("random_seed", 0)
        # one thread: HiGHS's parallel workers cost far more than they save on models this small,
        # and far more again when the cores are shared (0.3 s against 3 ms on a 15-step Rover DMAP)
        self.h.setOptionValue("threads", 1)
        self.cuts = 0
        self.pass_model()

    def pass_model(self) -> None:
        np, m = self.np, self.model
        ncol, nrow = len(m.lower), len(m.row_lower)
        integrality = np.zeros(ncol, dtype=np.int32)
        integrality[m.integer] = 1
        inf = self.h.getInfinity()

        def clip(values: list[float]) -> Any:
            return np.clip(np.array(values, dtype=np.float64), -inf, inf)

        self.h.passModel(
            ncol,
            nrow,
            len(m.index),
            int(self.hs.MatrixFormat.kRowwise),
            int(self.hs.ObjSense.kMinimize),
            0.0,
            np.zeros(ncol, dtype=np.float64),
            clip(m.lower),
            clip(m.upper),
            clip(m.row_lower),
            clip(m.row_upper),
            np.array(m.starts[:-1], dtype=np.int32),  # where each row starts (HiGHS adds the end)
            np.array(m.index, dtype=np.int32),
            np.array(m.value, dtype=np.float64),
            integrality,
        )

    def set_costs(self, costs: dict[int, float]) -> None:
        np = self.np
        ncol = len(self.model.lower)
        full = np.zeros(ncol, dtype=np.float64)
        for c, w in costs.items():
            full[c] += w
        self.h.changeColsCost(ncol, np.arange(ncol, dtype=np.int32), full)

    def run(self) -> BackendAnswer:
        request, model = self.request, self.model
        self.warm_start(request.start)
        if request.max_changes is not None:
            self.add_row(model.change_cost, -INF, request.max_changes + 0.5)
        if request.objective is None:
            self.set_costs(model.change_cost if request.minimal_change else {})
            answer = self.optimise()
            if answer.status is Answer.RECONFIGURED and not request.minimal_change:
                return BackendAnswer(Answer.RECONFIGURED, answer.assignment, None, detail=answer.detail)
            return answer
        sense = 1.0 if request.objective.direction == "minimize" else -1.0
        self.set_costs({c: sense * w for c, w in model.objective[1].items()})
        first = self.optimise()
        if first.status is not Answer.RECONFIGURED or not first.optimal or first.objective_value is None:
            return first
        # second phase: the fewest changes among the optima (the objective kept within a tolerance)
        best = sense * first.objective_value
        slack = 1e-7 * max(1.0, abs(best))
        terms = {c: sense * w for c, w in model.objective[1].items()}
        self.add_row(terms, -INF, best - sense * model.objective[0] + slack)
        self.set_costs(model.change_cost)
        self.warm_start(first.assignment)
        second = self.optimise()
        if (
            second.status is Answer.RECONFIGURED
            and second.objective_value is not None
            and sense * second.objective_value <= best + slack
        ):
            return BackendAnswer(
                Answer.RECONFIGURED, second.assignment, True, second.objective_value, detail=second.detail
            )
        return first

    def add_row(self, terms: dict[int, float], lo: float, hi: float) -> None:
        np = self.np
        inf = self.h.getInfinity()
        idx = np.array(list(terms), dtype=np.int32)
        val = np.array(list(terms.values()), dtype=np.float64)
        self.h.addRow(max(lo, -inf), min(hi, inf), len(idx), idx, val)

    def warm_start(self, assignment: tuple[int, ...] | None) -> None:
        """Give HiGHS a valid assignment as its first incumbent."""
        if assignment is None or len(assignment) != len(self.model.choice_columns):
            return
        np = self.np
        cols, vals = [], []
        for choice_cols, j in zip(self.model.choice_columns, assignment, strict=True):
            for i, c in enumerate(choice_cols):
                if c is not None:
                    cols.append(c)
                    vals.append(1.0 if i == j else 0.0)
        if cols:
            self.h.setSolution(len(cols), np.array(cols, dtype=np.int32), np.array(vals, dtype=np.float64))

    def optimise(self) -> BackendAnswer:
        """Solve; re-check the assignment by simulation and cut it off if only tolerances made it feasible."""
        hs, h = self.hs, self.h
        while True:
            left = self.deadline.left()
            if left <= 0:
                return BackendAnswer(Answer.TIMEOUT, detail="time limit reached before solving")
            h.setOptionValue("time_limit", left)
            h.run()
            status = h.getModelStatus()
            if status in (hs.HighsModelStatus.kInfeasible, hs.HighsModelStatus.kUnboundedOrInfeasible):
                # every column is determined by the binaries, so the MILP cannot be unbounded
                detail = "MILP infeasible" + (f" after {self.cuts} no-good cut(s)" if self.cuts else "")
                return BackendAnswer(Answer.INFEASIBLE, detail=detail)
            empty = status == hs.HighsModelStatus.kModelEmpty  # no column: every step has one modality left
            if not empty and h.getInfo().primal_solution_status != 2:
                return BackendAnswer(Answer.TIMEOUT, detail=h.modelStatusToString(status))
            values = [] if empty else list(h.getSolution().col_value)
            assignment = tuple(_chosen(cols, values) for cols in self.model.choice_columns)
            final = self.inst.simulate(assignment)
            if final is not None:
                optimal = empty or status == hs.HighsModelStatus.kOptimal
                value = None
                if self.request.objective is not None:
                    value = self.request.objective.expr.evaluate(final)
                return BackendAnswer(
                    Answer.RECONFIGURED, assignment, optimal, value, detail=h.modelStatusToString(status)
                )
            if self.cuts >= MAX_CUTS:
                return BackendAnswer(Answer.TIMEOUT, detail="too many assignments rejected by the simulator")
            self.cut(assignment)

    def cut(self, assignment: tuple[int, ...]) -> None:
        """Exclude one assignment: at most n − 1 of its n chosen binaries."""
        terms: dict[int, float] = {}
        for cols, j in zip(self.model.choice_columns, assignment, strict=True):
            c = cols[j]
            if c is not None:
                terms[c] = 1.0
        self.cuts += 1
        self.add_row(terms, -INF, len(terms) - 1.0)


def _chosen(cols: list[int | None], values: list[float]) -> int:
    """The modality whose binary is set (the largest, to be robust to the solver's tolerance)."""
    if cols[0] is None:
        return 0
    scores = [values[c] if c is not None else 0.0 for c in cols]
    return max(range(len(cols)), key=scores.__getitem__)
