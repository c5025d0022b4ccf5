"""SMT ReCon backend: z3 over linear real arithmetic, exact rationals (Ch. 5 encoding).

Layer 0 is the observation (constants); each later layer has a real variable
for each fluent the step may change, the others are shared with the layer
before (frame constraints compiled away). A step's modality is an integer
variable; every precondition and transition is an implication from it.
Fewest changes and objectives use z3's ``Optimize``; an infeasibility is
explained by an unsat core over the goal conditions and the preconditions.
Strict comparisons are encoded with a margin of STRICT_MARGIN·tolerance so
that an exact answer also passes the float simulation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from flexrr.deadline import Deadline, OutOfTime
from flexrr.recon.backends.solvers import solver_modules
from flexrr.recon.dmap import STRICT_MARGIN, Condition, DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Request, proven_by_invariants
from flexrr.task import expr as x


def _num(z3: Any, value: float) -> Any:
    return z3.RealVal(repr(float(value)))


def _expr(z3: Any, e: x.NumExpr, layer: Sequence[Any]) -> Any:
    if isinstance(e, x.Linear):
        terms = [_num(z3, c) * layer[v] for v, c in e.terms]
        if not terms:
            return _num(z3, e.const)
        total = terms[0] if len(terms) == 1 else z3.Sum(terms)
        return total + _num(z3, e.const) if e.const else total
    args = [_expr(z3, a, layer) for a in e.args]
    if e.op == "+":
        return z3.Sum(args)
    if e.op == "*":
        result = args[0]
        for a in args[1:]:
            result = result * a
        return result
    return args[0] / args[1]


def _changes(z3: Any, ctx: Any, mods: Sequence[Any], current: Sequence[int]) -> Any:
    """The number of steps whose modality differs from the plan's (a pruned one always does)."""
    return z3.Sum(
        [
            z3.If(m != c, z3.IntVal(1, ctx), z3.IntVal(0, ctx))
            if m is not None
            else z3.IntVal(0 if c == 0 else 1, ctx)
            for m, c in zip(mods, current, strict=True)
        ]
        + [z3.IntVal(0, ctx)]
    )


def _comparison(z3: Any, c: Condition, layer: Sequence[Any], tol: float) -> Any:
    e = _expr(z3, c.expr, layer)
    margin = _num(z3, STRICT_MARGIN * tol)
    if c.op == ">=":
        return e >= 0
    if c.op == ">":
        return e >= margin
    if c.op == "<=":
        return e <= 0
    if c.op == "<":
        return e <= -margin
    return e == 0


class SmtBackend:
    name = "smt"
    bounds_changes = False

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer:
        if (proof := proven_by_invariants(instance)) is not None:
            return proof
        if instance.reads_undefined():
            return BackendAnswer(
                Answer.UNSUPPORTED, detail="an observed fluent the plan changes is undefined"
            )
        try:
            (z3,) = solver_modules(("z3",), request.deadline)
        except OutOfTime:
            return BackendAnswer(Answer.TIMEOUT, detail="too little time left to load z3")
        try:
            if request.objective is None:
                return self._fewest(z3, instance, request)
            return self._optimise(z3, instance, request)
        except OutOfTime:
            return BackendAnswer(Answer.TIMEOUT, detail="the budget ran out while building the encoding")

    def _fewest(self, z3: Any, inst: DmapInstance, request: Request) -> BackendAnswer:
        """Any assignment, or the fewest changes by descending bounds on one incremental solver.

        Each model with c changes is followed by the constraint "at most c − 1
        changes"; the first unsat proves the last model minimal. (z3's
        ``Optimize`` on the same encoding is 10-100x slower on the §7.3 suites.)
        """
        ctx = z3.main_ctx()
        deadline = request.deadline
        solver = z3.Solver(ctx=ctx)
        mods, _, _ = self._encode(z3, ctx, inst, solver, track=False, deadline=deadline)
        changes = _changes(z3, ctx, mods, inst.current)
        best: tuple[int, ...] | None = None
        while True:
            if deadline.expired():
                result = z3.unknown
            else:
                solver.set("timeout", deadline.ms_left())
                result = solver.check()
            if result == z3.sat:
                model = solver.model()
                best = tuple(
                    model.eval(m, model_completion=True).as_long() if m is not None else 0 for m in mods
                )
                count = inst.changes(best)
                if not request.minimal_change or count == 0:
                    return BackendAnswer(Answer.RECONFIGURED, best, True if request.minimal_change else None)
                solver.add(changes <= count - 1)
                continue
            if result == z3.unsat:
                if best is not None:
                    return BackendAnswer(Answer.RECONFIGURED, best, True, detail="fewest changes proven")
                return BackendAnswer(
                    Answer.INFEASIBLE, conflict=self._core(z3, inst, deadline), detail="unsat"
                )
            if best is not None:
                return BackendAnswer(Answer.RECONFIGURED, best, False, detail="budget ran out")
            return BackendAnswer(Answer.TIMEOUT, detail=str(solver.reason_unknown()))

    def _optimise(self, z3: Any, inst: DmapInstance, request: Request) -> BackendAnswer:
        """The objective's optimum, then the fewest changes, with z3's ``Optimize`` (lexicographic)."""
        assert request.objective is not None
        ctx = z3.main_ctx()
        deadline = request.deadline
        solver = z3.Optimize(ctx=ctx)
        mods, _, final = self._encode(z3, ctx, inst, solver, track=False, deadline=deadline)
        solver.set("timeout", deadline.ms_left())
        objective = _expr(z3, request.objective.expr, final)
        if request.objective.direction == "minimize":
            solver.minimize(objective)
        else:
            solver.maximize(objective)
        solver.minimize(_changes(z3, ctx, mods, inst.current))
        result = solver.check()
        if result == z3.sat:
            model = solver.model()
            assignment = tuple(
                model.eval(m, model_completion=True).as_long() if m is not None else 0 for m in mods
            )
            v = model.eval(objective, model_completion=True)
            value = float(v.as_fraction()) if z3.is_rational_value(v) else float(v.as_decimal(12).rstrip("?"))
            return BackendAnswer(Answer.RECONFIGURED, assignment, True, value)
        if result == z3.unsat:
            return BackendAnswer(Answer.INFEASIBLE, conflict=self._core(z3, inst, deadline), detail="unsat")
        return BackendAnswer(Answer.TIMEOUT, detail=str(solver.reason_unknown()))

    def _encode(
        self, z3: Any, ctx: Any, inst: DmapInstance, solver: Any, track: bool, deadline: Deadline
    ) -> tuple[list[Any], dict[str, str], list[Any]]:
        """Assert the DMAP into ``solver``; raises OutOfTime if building it outlasts ``deadline``."""
        tol = inst.tolerance
        layer: list[Any] = [_num(z3, v) for v in inst.defined_initial]
        mods: list[Any] = []
        tracked: dict[str, str] = {}

        def add(constraint: Any, label: str) -> None:
            if track:
                name = f"c{len(tracked)}"
                tracked[name] = label
                solver.assert_and_track(constraint, z3.Bool(name, ctx))
            else:
                solver.add(constraint)

        for k, options in enumerate(inst.choices):
            deadline.check()
            step = inst.start + k
            m = z3.Int(f"m{step}", ctx) if len(options) > 1 else None
            if m is not None:
                solver.add(m >= 0, m < len(options))
            mods.append(m)
            for j, choice in enumerate(options):
                chosen = (m == j) if m is not None else z3.BoolVal(True, ctx)
                for cond in choice.conditions:
                    add(
                        z3.Implies(chosen, _comparison(z3, cond, layer, tol)),
                        f"step {step} @{choice.name}: {cond.text}",
                    )
            touched = sorted({v for choice in options for v, _ in choice.effects})
            if touched:
                nxt = list(layer)
                for v in touched:
                    nxt[v] = z3.Real(f"v{step + 1}_{v}", ctx)
                for j, choice in enumerate(options):
                    chosen = (m == j) if m is not None else z3.BoolVal(True, ctx)
                    effects = dict(choice.effects)
                    for v in touched:
                        value = _expr(z3, effects[v], layer) if v in effects else layer[v]
                        solver.add(z3.Implies(chosen, nxt[v] == value))
                layer = nxt
        for cond in inst.goal:
            add(_comparison(z3, cond, layer, tol), f"goal: {cond.text}")
        return mods, tracked, layer

    def _core(self, z3: Any, inst: DmapInstance, deadline: Deadline) -> tuple[str, ...]:
        """Re-solve with tracked constraints and name the ones in an (approximately minimal) unsat core.

        By ``deadline``; none are named if that is not enough.
        """
        ctx = z3.main_ctx()
        solver = z3.Solver(ctx=ctx)
        solver.set("core.minimize", True)
        try:
            _, tracked, _ = self._encode(z3, ctx, inst, solver, track=True, deadline=deadline)
        except OutOfTime:
            return ()
        if deadline.expired():
            return ()
        solver.set("timeout", deadline.ms_left())
        if solver.check() != z3.unsat:
            return ()
        return tuple(sorted(tracked[str(b)] for b in solver.unsat_core()))
