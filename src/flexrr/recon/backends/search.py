"""Native ReCon backend: depth-first search over modalities with forward simulation.

Each node is a layer's numeric state; children are the step's modalities,
the plan's own modality first (the cheapest change: none). Prunings:

* **interval bounds.** Forward interval propagation over every modality gives
  each variable's range in every layer; from it, for each goal condition
  (as forms ``f ≥ 0``) and each step, the most each modality can add to f
  (exact for constant increments, an interval bound for the Rover's
  data-dependent ``comm``). The final f is then at most
  ``f(now) + Σ (the plan's modality's gain) + the d largest extra gains``
  of a change, with d the changes still allowed; a goal no completion can
  reach cuts the branch. The same bound on the sum of two goal forms (each
  scaled by the most a change can add to it) sees trade-offs that each
  alone misses: a faster drive saves time and costs power.
* **fewest changes by iterative deepening.** The search runs with at most
  0, 1, 2, … changes; the first solution found is minimal, and the bound
  above is as tight as the allowance from the first node on. An iteration in
  which nothing was cut by the allowance was exhaustive: no solution at all.
* **objectives** (§7.4) by branch and bound on the objective's interval bound.
* a memo of (layer, values) that failed with at least the same allowance.

The search is exhaustive, so "no solution" is a proof (thesis Theorem 1's
premise: the propositional part is untouched).
"""

from __future__ import annotations

import bisect
import math
import sys
from collections.abc import Sequence

from flexrr.recon.dmap import Choice, DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Request, proven_by_invariants
from flexrr.task import expr as x

INF = math.inf
Interval = tuple[float, float]
#: The memo's allowance for a state that fails whatever the number of changes.
ANY = sys.maxsize


class _Timeout(Exception):
    pass


class _Found(Exception):
    pass


def _lin_interval(e: x.Linear, layer: Sequence[Interval]) -> Interval:
    lo = hi = e.const
    for v, c in e.terms:
        a, b = c * layer[v][0], c * layer[v][1]
        if math.isnan(a) or math.isnan(b):
            return (-INF, INF)
        if a > b:
            a, b = b, a
        lo += a
        hi += b
    return lo, hi


def _layers(inst: DmapInstance) -> list[list[Interval]]:
    """Forward interval propagation: the values a variable can take in layer k, over all modalities."""
    layer: list[Interval] = [(v, v) if not math.isnan(v) else (-INF, INF) for v in inst.initial]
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


def _gain(choice: Choice, form: x.Linear, layer: Sequence[Interval]) -> float:
    """The most ``choice`` can add to ``form`` (over the variables) from a state within ``layer``."""
    effects = dict(choice.effects)
    total = x.Linear(0.0)
    for v, w in form.terms:
        e = effects.get(v)
        if e is None:
            continue
        if not isinstance(e, x.Linear):
            return INF
        total = total.plus(e.plus(x.Linear(0.0, ((v, -1.0),))).scaled(w))
    hi = _lin_interval(total, layer)[1]
    return hi if not math.isnan(hi) else INF


class _Bound:
    """An upper bound on a form ``f`` over the last layer, from layer k with at most d more changes.

    ``base[k]`` is what the plan's own modalities of steps k.. can add at most,
    ``top[k][d]`` the d largest extra gains of a change among them.
    """

    def __init__(
        self,
        form: x.Linear,
        strict: bool,
        inst: DmapInstance,
        layers: list[list[Interval]],
        tol: float | None = None,
        goals: tuple[str, ...] = (),
    ) -> None:
        self.form = form
        self.strict = strict
        self.tol = inst.tolerance if tol is None else tol
        self.goals = goals  # the goal conditions the form comes from
        n = inst.steps
        self.base = [0.0] * (n + 1)
        self.top: list[list[float]] = [[0.0] for _ in range(n + 1)]
        extras: list[float] = []  # sorted ascending
        for k in range(n - 1, -1, -1):
            gains = [_gain(choice, form, layers[k]) for choice in inst.choices[k]]
            cur = inst.current[k]
            mine = gains[cur] if cur >= 0 else max(gains, default=0.0)
            best = max(gains, default=0.0)
            extra = 0.0 if mine == INF or cur < 0 else best - mine
            self.base[k] = self.base[k + 1] + mine
            if extra > 0.0:
                bisect.insort(extras, extra)
            sums = [0.0]
            for g in reversed(extras):
                sums.append(sums[-1] + g)
            self.top[k] = sums

    def fails(self, k: int, values: Sequence[float], allowed: int) -> int:
        """Whether a completion from ``values`` at layer k reaches ``f ≥ 0`` (``f > 0`` if strict).

        0: maybe; 1: no completion does; 2: none with at most ``allowed`` changes does.
        """
        now = self.form.evaluate(values) + self.base[k]
        if math.isnan(now):
            return 0
        top = self.top[k]
        limit = -self.tol if not self.strict else self.tol
        if (now + top[-1] <= limit) if self.strict else (now + top[-1] < limit):
            return 1
        if allowed >= len(top) - 1:
            return 0
        upper = now + top[allowed]
        return 2 if ((upper <= limit) if self.strict else (upper < limit)) else 0


#: At most this many pairwise sums (their cost per node grows with their number).
MAX_COMBINED = 10


def _combined(bounds: list[_Bound], inst: DmapInstance, layers: list[list[Interval]]) -> list[_Bound]:
    """Bounds on weighted sums of two goal forms: both must hold, so must any such sum.

    One form's gain is often the other's loss (a faster drive saves time and
    costs power); the sum sees the trade-off, each form alone does not. The
    forms are scaled by the most a change can add to them.
    """
    out: list[_Bound] = []
    scales = [b.top[0][-1] for b in bounds]
    for i in range(len(bounds)):
        for j in range(i + 1, len(bounds)):
            si, sj = scales[i], scales[j]
            if not (0 < si < INF and 0 < sj < INF) or len(out) >= MAX_COMBINED:
                continue
            form = bounds[i].form.scaled(1.0 / si).plus(bounds[j].form.scaled(1.0 / sj))
            if form.terms:
                tol = (1.0 / si + 1.0 / sj) * inst.tolerance
                out.append(_Bound(form, False, inst, layers, tol, bounds[i].goals + bounds[j].goals))
    return out


def _forms(op: str) -> list[tuple[float, bool]]:
    """``e op 0`` as forms ``sign·e ≥ 0`` (strict: ``> 0``)."""
    return {
        ">=": [(1.0, False)],
        ">": [(1.0, True)],
        "<=": [(-1.0, False)],
        "<": [(-1.0, True)],
        "=": [(1.0, False), (-1.0, False)],
    }[op]


class SearchBackend:
    """The search, within the request's time budget and, optionally, a budget of nodes.

    With ``node_limit`` the search gives up (a ``TIMEOUT``, with the best
    assignment found so far if any) after about that many nodes, whatever the
    machine's load: the ``auto`` backend uses it to try the search first.
    """

    name = "search"
    bounds_changes = False

    def __init__(self, node_limit: int | None = None) -> None:
        self.node_limit = node_limit

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer:
        if (proof := proven_by_invariants(instance)) is not None:
            return proof
        return _Search(instance, request, self.node_limit).run()


class _Search:
    def __init__(self, inst: DmapInstance, request: Request, node_limit: int | None = None) -> None:
        self.inst = inst
        self.request = request
        self.node_limit = node_limit if node_limit is not None else sys.maxsize
        self.tol = inst.tolerance
        self.deadline = request.deadline
        self.nodes = 0
        layers = _layers(inst)
        self.bounds = [
            _Bound(c.expr.scaled(sign), strict, inst, layers, goals=(f"goal: {c.text}",))
            for c in inst.goal
            if isinstance(c.expr, x.Linear)
            for sign, strict in _forms(c.op)
        ]
        self.bounds += _combined(self.bounds, inst, layers)
        objective = request.objective
        self.objective: x.Linear | None = None
        self.objective_bound: _Bound | None = None
        self.sign = 1.0
        if objective is not None:
            if not isinstance(objective.expr, x.Linear):
                raise ValueError("the search backend optimises linear objectives only")
            self.objective = objective.expr
            self.sign = 1.0 if objective.direction == "minimize" else -1.0
            # the least value of sign·objective is −(the most −sign·objective can reach)
            self.objective_bound = _Bound(objective.expr.scaled(-self.sign), False, inst, layers)
        self.mode = "objective" if objective is not None else ("fewest" if request.minimal_change else "any")
        # steps whose plan modality invariant analysis pruned cost a change whatever is chosen
        self.forced = [0] * (inst.steps + 1)
        for k in range(inst.steps - 1, -1, -1):
            self.forced[k] = self.forced[k + 1] + (1 if inst.current[k] < 0 else 0)
        self.limit = ANY  # the most changes allowed in this iteration
        self.cuts = 0  # branches cut by the allowance (not by the goals) in this iteration
        self.best: tuple[int, ...] | None = None
        self.best_changes = ANY
        self.best_value = INF  # sign-adjusted objective (always minimised)
        self.memo: dict[tuple[int, tuple[float, ...]], int] = {}
        self.path: list[int] = []
        self.conflict: tuple[str, ...] = ()
        # order: the plan's modality first, then the others
        self.orders = [
            ([c] if c >= 0 else []) + [j for j in range(len(options)) if j != c]
            for options, c in zip(inst.choices, inst.current, strict=True)
        ]

    def run(self) -> BackendAnswer:
        finished = True
        try:
            if self.mode == "fewest":
                self.deepen()
            else:
                self.dfs(0, tuple(self.inst.initial), 0)
        except _Timeout:
            finished = False
        except _Found:
            pass
        if self.best is None:
            status = Answer.INFEASIBLE if finished else Answer.TIMEOUT
            detail = "exhaustive search" if finished else f"gave up after {self.nodes} nodes"
            if finished and self.conflict:
                detail = "interval bounds"
            conflict = self.conflict if finished else ()
            return BackendAnswer(status, conflict=conflict, nodes=self.nodes, detail=detail)
        optimal: bool | None = None if self.mode == "any" else finished
        value = self.sign * self.best_value if self.objective is not None else None
        return BackendAnswer(Answer.RECONFIGURED, self.best, optimal, value, nodes=self.nodes)

    def deepen(self) -> None:
        """Allow 0, 1, 2, … changes; stop at the first solution or at an iteration nothing cut."""
        for limit in range(self.forced[0], self.inst.steps + 1):
            self.limit, self.cuts = limit, 0
            self.dfs(0, tuple(self.inst.initial), 0)
            if self.cuts == 0:
                return  # exhaustive: no assignment at all

    # ------------------------------------------------------------ search
    def pruned(self, k: int, values: tuple[float, ...], allowed: int) -> bool:
        """Whether the bounds cut the node; a cut only the allowance causes counts in ``cuts``."""
        budget_cut = False
        for bound in self.bounds:
            verdict = bound.fails(k, values, allowed)
            if verdict == 1:
                if k == 0:  # before any choice: these goals cannot hold together, whatever the modalities
                    self.conflict = bound.goals
                return True
            budget_cut = budget_cut or verdict == 2
        if budget_cut:
            self.cuts += 1
            return True
        ob = self.objective_bound
        if ob is not None and self.best is not None:
            top = ob.top[k]
            least = -(ob.form.evaluate(values) + ob.base[k] + top[-1])
            if least > self.best_value + 1e-9 * max(1.0, abs(self.best_value)):
                return True
        return False

    def dfs(self, k: int, values: tuple[float, ...], changes: int) -> None:
        self.nodes += 1
        if self.nodes > self.node_limit or (self.nodes & 255 == 0 and self.deadline.expired()):
            raise _Timeout
        inst = self.inst
        if k == inst.steps:
            for cond in inst.goal:
                if not cond.holds(values, self.tol):
                    return
            self.record(values, changes)
            return
        allowed = ANY if self.limit == ANY else self.limit - changes - self.forced[k]
        if allowed < 0:
            self.cuts += 1
            return
        objective_mode = self.mode == "objective"
        key = (k, values)
        if not objective_mode:
            seen = self.memo.get(key)
            if seen is not None and seen >= allowed:
                if seen != ANY:
                    self.cuts += 1
                return
        cuts_before = self.cuts
        if self.pruned(k, values, allowed):
            if not objective_mode:
                self.memo[key] = ANY if self.cuts == cuts_before else max(allowed, self.memo.get(key, -1))
            return
        options = inst.choices[k]
        current = inst.current[k]
        tol = self.tol
        for j in self.orders[k]:
            cost = 1 if j != current else 0
            if current >= 0 and cost > allowed:
                self.cuts += 1
                continue
            choice = options[j]
            ok = True
            for cond in choice.conditions:
                if not cond.holds(values, tol):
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
        if not objective_mode:
            self.memo[key] = ANY if self.cuts == cuts_before else max(allowed, self.memo.get(key, -1))

    def record(self, values: tuple[float, ...], changes: int) -> None:
        if self.mode == "objective":
            assert self.objective is not None
            value = self.sign * self.objective.evaluate(values)
            scale = 1e-9 * max(1.0, abs(self.best_value)) if self.best is not None else 0.0
            better = self.best is None or value < self.best_value - scale
            tie = self.best is not None and abs(value - self.best_value) <= scale
            if better or (tie and changes < self.best_changes):
                self.best, self.best_value, self.best_changes = tuple(self.path), value, changes
            return
        self.best, self.best_changes = tuple(self.path), changes
        raise _Found
