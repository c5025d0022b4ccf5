"""The Dynamic Modality Allocation Problem (Def. 11-12) as a backend-independent model (Ch. 5).

:class:`Dmap` compiles a plan once (Alg. 2, line 1): for every step and every
modality of its action, the numeric preconditions and the *composed*
transition of each fluent it changes (PDDL 2.1: every right-hand side reads
the state before the step). :meth:`Dmap.at` then derives the instance for the
observed state Sⁱ before step i (Alg. 3's update, with executed steps in the
``exec`` modality dropped from the decision):

* invariant analysis (§5.4.1): fluents that no modality of a remaining step
  changes are constants, substituted away; a product such as
  ``distance * burn`` becomes a number, a comparison between constants is
  decided at once, a modality whose precondition becomes a false constant is
  pruned, and a goal that becomes false proves the DMAP infeasible;
* modality-independent fluents (beyond §5.4): a fluent that every modality of
  every remaining step changes in the same way, from fluents of the same kind
  only, takes the same value in a layer whatever the modalities are (a
  DriverLog truck's load and fuel rates). It is simulated once and becomes a
  per-layer constant, so ``(* (fuel-per-minute t1) (time-to-drive a b))`` is a
  constant increment and a load modality that the load rules out is pruned;
* normalisation (§5.4.3): every remaining expression is a linear form over the
  *variable* fluents (a :class:`~flexrr.task.expr.Linear`), or a small
  non-linear tree where no substitution could linearise it.

Backends (:mod:`flexrr.recon.backends`) read the :class:`DmapInstance` only.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

from flexrr.task import expr as x
from flexrr.task.plan import Plan, Step
from flexrr.task.task import State, Task

# Strict comparisons are encoded with this margin (in units of the tolerance) by
# the exact backends, so that their answers also pass the float simulation.
STRICT_MARGIN = 2.0


@dataclass(frozen=True, slots=True)
class Condition:
    """``expr op 0`` over the variables of an instance; ``text`` is the ground PDDL condition."""

    expr: x.NumExpr
    op: str
    text: str

    def holds(self, values: Sequence[float], tol: float) -> bool:
        return x.NumCondition(self.expr, self.op, self.text).holds(values, tol)


@dataclass(frozen=True, slots=True)
class Choice:
    """One modality of one remaining step: conditions on the layer before, new values after.

    ``effects`` maps a variable index to its value after the step, as an
    expression over the layer before; variables not listed keep their value.
    """

    name: str
    conditions: tuple[Condition, ...]
    effects: tuple[tuple[int, x.NumExpr], ...]


@dataclass(frozen=True, slots=True)
class DmapStats:
    steps: int
    modality_variables: int
    numeric_variables: int
    constraints: int
    invariant_fluents: int
    determined_fluents: int
    pruned_modalities: int
    decided_conditions: int
    build_s: float
    update_s: float

    def as_json(self) -> dict[str, float | int]:
        return {
            "steps": self.steps,
            "modality_variables": self.modality_variables,
            "numeric_variables": self.numeric_variables,
            "constraints": self.constraints,
            "invariant_fluents": self.invariant_fluents,
            "determined_fluents": self.determined_fluents,
            "pruned_modalities": self.pruned_modalities,
            "decided_conditions": self.decided_conditions,
            "build_s": self.build_s,
            "update_s": self.update_s,
        }


@dataclass(frozen=True, slots=True)
class DmapInstance:
    """The DMAP ⟨π, i, Sⁱ, G_num⟩ after invariant analysis and normalisation.

    ``choices[k]`` are the modalities still possible for plan step ``start + k``;
    ``current[k]`` is the index among them of the step's modality in the plan
    (-1 when invariant analysis pruned it). ``infeasible`` holds the reason when
    the instance is proved infeasible without search (a false constant goal,
    or a step left with no modality). ``fixed_final`` is the value in the last
    layer of every task fluent that is not a variable (by fluent id; ``nan``
    for the variables), for objectives that read one.
    """

    start: int
    variables: tuple[str, ...]
    variable_ids: tuple[int, ...]
    initial: tuple[float, ...]
    choices: tuple[tuple[Choice, ...], ...]
    current: tuple[int, ...]
    goal: tuple[Condition, ...]
    tolerance: float
    infeasible: str | None
    stats: DmapStats
    fixed_final: tuple[float, ...] = ()

    @property
    def steps(self) -> int:
        return len(self.choices)

    @property
    def linear(self) -> bool:
        """True when every condition and transition is a linear form (what the MILP backend needs)."""
        exprs: list[x.NumExpr] = [c.expr for c in self.goal]
        for options in self.choices:
            for choice in options:
                exprs.extend(c.expr for c in choice.conditions)
                exprs.extend(e for _, e in choice.effects)
        return all(isinstance(e, x.Linear) for e in exprs)

    def simulate(self, assignment: Sequence[int]) -> tuple[float, ...] | None:
        """The final values under ``assignment`` (choice indices), or None if a condition fails."""
        values = list(self.initial)
        tol = self.tolerance
        for options, j in zip(self.choices, assignment, strict=True):
            choice = options[j]
            for cond in choice.conditions:
                if not cond.holds(values, tol):
                    return None
            if choice.effects:
                new = list(values)
                for var, e in choice.effects:
                    new[var] = e.evaluate(values)
                values = new
        for cond in self.goal:
            if not cond.holds(values, tol):
                return None
        return tuple(values)

    def reads_undefined(self) -> bool:
        """True when a choice or the goal reads a variable that is undefined (``nan``) in the observation."""
        unknown = {k for k, v in enumerate(self.initial) if math.isnan(v)}
        if not unknown:
            return False
        exprs: list[x.NumExpr] = [c.expr for c in self.goal]
        for options in self.choices:
            for choice in options:
                exprs.extend(c.expr for c in choice.conditions)
                exprs.extend(e for _, e in choice.effects)
        return any(e.fluents() & unknown for e in exprs)

    @property
    def defined_initial(self) -> tuple[float, ...]:
        """The observation with undefined variables at 0: for encodings, when none is read (:meth:`reads_undefined`)."""
        return tuple(0.0 if math.isnan(v) else v for v in self.initial)

    def changes(self, assignment: Sequence[int]) -> int:
        """How many steps ``assignment`` puts in another modality than the plan's."""
        return sum(1 for j, c in zip(assignment, self.current, strict=True) if j != c)


def _compose(effects: Sequence[x.NumEffect]) -> dict[int, x.NumExpr]:
    """Each changed fluent's value after the effects, as an expression over the state before."""
    out: dict[int, x.NumExpr] = {}
    for e in effects:
        current = out.get(e.target, x.Linear(0.0, ((e.target, 1.0),)))
        if e.op == "increase":
            out[e.target] = x.add(current, e.expr)
        elif e.op == "decrease":
            out[e.target] = x.add(current, x.scale(e.expr, -1.0))
        elif e.op == "assign":
            out[e.target] = e.expr
        elif e.op == "scale-up":
            out[e.target] = x.multiply(current, e.expr)
        else:
            out[e.target] = x.NonLinear("/", (current, e.expr))
    return out


@dataclass(frozen=True, slots=True)
class _CompiledModality:
    name: str
    conditions: tuple[x.NumCondition, ...]
    transitions: tuple[tuple[int, x.NumExpr], ...]
    blocked: bool


class Dmap:
    """A plan compiled once for reconfiguration; :meth:`at` gives the DMAP at any step."""

    def __init__(self, task: Task, plan: Plan) -> None:
        started = time.perf_counter()
        self.task = task
        self.plan = plan
        self.steps: list[tuple[_CompiledModality, ...]] = []
        for step in plan:
            self.steps.append(
                tuple(
                    _CompiledModality(
                        m.name, m.preconditions, tuple(sorted(_compose(m.effects).items())), bool(m.blocked)
                    )
                    for m in step.action.modalities
                )
            )
        self.build_s = time.perf_counter() - started

    def at(self, start: int, state: State, goals: Sequence[x.NumCondition] | None = None) -> DmapInstance:
        """The DMAP for the steps ``start..`` from the observed ``state`` (before step ``start``).

        ``goals``: the numeric goals to meet, the task's by default (ReCon's
        policy passes goals tightened by a reserve, on the same model).
        """
        if not 0 <= start <= len(self.plan):
            raise ValueError(f"step {start} is outside the plan (0..{len(self.plan)})")
        started = time.perf_counter()
        task = self.task
        suffix = self.steps[start:]
        changed: set[int] = set()
        for options in suffix:
            for mod in options:
                changed.update(f for f, _ in mod.transitions)
        determined = _determined(suffix, changed)
        variables = sorted(changed - determined)
        index = {f: k for k, f in enumerate(variables)}
        layers = _determined_layers(suffix, determined, state.values)
        # variables certainly undefined before the step: undefined in the observation, assigned by no step yet
        undefined = {index[f] for f in variables if math.isnan(state.values[f])}
        steps = _Steps(index, task.tolerance, undefined)
        for offset, options in enumerate(suffix):
            steps.add(self.plan[start + offset], start + offset, options, layers[offset])
        wanted = task.goal.numeric if goals is None else goals
        goal, decided, goal_infeasible = _goal(wanted, index, layers[-1], determined, task.tolerance)
        stats = DmapStats(
            steps=len(steps.choices),
            modality_variables=len(steps.choices),
            numeric_variables=len(variables) + steps.touched,
            constraints=steps.constraints
            + len(goal)
            + len(variables),  # goal, layer 0 fixed to the observation
            invariant_fluents=len(task.fluents) - len(changed),
            determined_fluents=len(determined),
            pruned_modalities=steps.pruned,
            decided_conditions=steps.decided + decided,
            build_s=self.build_s,
            update_s=time.perf_counter() - started,
        )
        return DmapInstance(
            start=start,
            variables=tuple(task.fluents[f] for f in variables),
            variable_ids=tuple(variables),
            initial=tuple(state.values[f] for f in variables),
            choices=tuple(steps.choices),
            current=tuple(steps.current),
            goal=tuple(goal),
            tolerance=task.tolerance,
            infeasible=steps.infeasible if steps.infeasible is not None else goal_infeasible,
            stats=stats,
            fixed_final=tuple(math.nan if f in index else v for f, v in enumerate(layers[-1])),
        )


class _Steps:
    """The remaining steps' choices over the variables ``index``, added one step after the other, with counts."""

    def __init__(self, index: dict[int, int], tolerance: float, undefined: set[int]) -> None:
        self.index = index
        self.tolerance = tolerance
        self.undefined = undefined
        self.choices: list[tuple[Choice, ...]] = []
        self.current: list[int] = []
        self.pruned = self.decided = self.constraints = self.touched = 0
        self.infeasible: str | None = None

    def add(
        self, step: Step, number: int, options: tuple[_CompiledModality, ...], values: Sequence[float]
    ) -> None:
        """The modalities of plan step ``number`` that can still run in the layer ``values``."""
        kept: list[Choice] = []
        cur = -1
        touched: set[int] = set()
        for mod in options:
            choice = self._choice(mod, values)
            if choice is None:
                self.pruned += 1
                continue
            touched.update(k for k, _ in choice.effects)
            if mod.name == step.modality.name:
                cur = len(kept)
            kept.append(choice)
            self.constraints += len(choice.conditions) + len(choice.effects)
        if not kept and self.infeasible is None:
            self.infeasible = f"no modality of step {number} {step.action.name} can run"
        self.touched += len(touched)
        self.undefined.difference_update(
            touched
        )  # a modality kept gives them a value (it reads nothing undefined)
        self.choices.append(tuple(kept))
        self.current.append(cur)

    def _choice(self, mod: _CompiledModality, values: Sequence[float]) -> Choice | None:
        """``mod`` over the variables, its conditions that the layer decides dropped; ``None`` when pruned."""
        index, tol = self.index, self.tolerance
        if mod.blocked or _cannot_run(mod, index, values, self.undefined):
            return None
        conds: list[Condition] = []
        for c in mod.conditions:
            e = x.project(c.expr, index, values)  # over the variables, the rest by the layer's values
            if isinstance(e, x.Linear) and e.is_constant:
                self.decided += 1
                if x.NumCondition(e, c.op, c.text).holds((), tol):
                    continue
                return None
            conds.append(Condition(e, c.op, c.text))
        effects = tuple((index[f], x.project(e, index, values)) for f, e in mod.transitions if f in index)
        return Choice(mod.name, tuple(conds), effects)


def _goal(
    goals: Sequence[x.NumCondition],
    index: dict[int, int],
    final: Sequence[float],
    determined: set[int],
    tol: float,
) -> tuple[list[Condition], int, str | None]:
    """The goal conditions over the variables, how many the last layer decides, and why it is infeasible if so."""
    goal: list[Condition] = []
    decided = 0
    infeasible: str | None = None
    for c in goals:
        e = x.project(c.expr, index, final)
        if isinstance(e, x.Linear) and e.is_constant:
            decided += 1
            if not x.NumCondition(e, c.op, c.text).holds((), tol) and infeasible is None:
                reason = "no remaining step changes what it reads"
                if c.expr.fluents() & determined:
                    reason = "what it reads does not depend on the remaining modalities"
                infeasible = f"the goal {c.text} cannot hold: {reason}"
            continue
        goal.append(Condition(e, c.op, c.text))
    return goal, decided, infeasible


def _cannot_run(
    mod: _CompiledModality, index: dict[int, int], values: Sequence[float], undefined: set[int]
) -> bool:
    """True when ``mod`` certainly cannot run at its step (PDDL 2.1, SPEC §3), whatever the other choices.

    It cannot when it reads a fluent that is certainly undefined — a
    variable in ``undefined``, or a fixed value that is ``nan`` in the layer
    ``values`` — (a transition reads what its right-hand side reads and,
    unless it is an assignment, its own fluent: ``increase`` of an undefined
    fluent is an error), or when a transition divides by a fixed zero
    (``scale-down`` by zero, ``/`` by zero).
    """

    def unknown(f: int) -> bool:
        k = index.get(f)
        return k in undefined if k is not None else math.isnan(values[f])

    if any(unknown(f) for c in mod.conditions for f in c.expr.fluents()):
        return True
    return any(
        any(unknown(f) for f in e.fluents()) or _divides_by_zero(x.project(e, index, values))
        for _, e in mod.transitions
    )


def _divides_by_zero(e: x.NumExpr) -> bool:
    """A projected expression that is undefined whatever the variables: ``nan``, or a division by a fixed 0."""
    if isinstance(e, x.Linear):
        return e.is_constant and math.isnan(e.const)
    if e.op == "/":
        den = e.args[1]
        if isinstance(den, x.Linear) and den.is_constant and (den.const == 0.0 or math.isnan(den.const)):
            return True
    return any(_divides_by_zero(a) for a in e.args)


def _identity(f: int) -> x.NumExpr:
    return x.Linear(0.0, ((f, 1.0),))


def _determined(suffix: Sequence[tuple[_CompiledModality, ...]], changed: set[int]) -> set[int]:
    """The changed fluents whose value in every layer does not depend on the modalities.

    A fluent qualifies when, at every step, all runnable modalities give it
    the same new value expression, and every fluent that expression reads
    qualifies too or is unchanged (a greatest fixpoint).
    """
    candidates = set(changed)
    reads: dict[int, set[int]] = {f: set() for f in changed}
    for options in suffix:
        runnable = [m for m in options if not m.blocked]
        if not runnable:
            continue
        maps = [dict(m.transitions) for m in runnable]
        for f in changed:
            exprs = [mp.get(f, _identity(f)) for mp in maps]
            if any(e != exprs[0] for e in exprs[1:]):
                candidates.discard(f)
            else:
                reads[f] |= set(exprs[0].fluents())
    while True:
        drop = {f for f in candidates if any(g in changed and g not in candidates for g in reads[f])}
        if not drop:
            return candidates
        candidates -= drop


def _determined_layers(
    suffix: Sequence[tuple[_CompiledModality, ...]], determined: set[int], values: Sequence[float]
) -> list[tuple[float, ...]]:
    """The state's values per layer with the determined fluents simulated (others as observed)."""
    current = tuple(values)
    layers = [current]
    for options in suffix:
        runnable = [m for m in options if not m.blocked]
        if determined and runnable:
            updates = [(f, e.evaluate(current)) for f, e in runnable[0].transitions if f in determined]
            if updates:
                new = list(current)
                for f, v in updates:
                    new[f] = v
                current = tuple(new)
        layers.append(current)
    return layers
