"""A direct, uncompiled interpreter of the lifted model: the reference the ADL compilation is tested against.

It evaluates a precondition or goal formula as written (after the checker's
negation normal form): quantifiers range over the objects of their types
*when evaluated*, nothing is ground to disjunctive normal form, nothing is
split, and conditional effects fire by evaluating their lifted condition.
States are ground atom texts (static ones included) and a dict of every
fluent's value. :func:`reference_predict` mirrors the predictor's verdicts
(Def. 10): a propositional failure is one that holds even when every
comparison over changing fluents is taken to be true.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from itertools import product

from flexrr.lang import model as m
from flexrr.lang.write import atom_text, fluent_text
from flexrr.task.expr import compare


@dataclass(frozen=True)
class RefState:
    atoms: frozenset[str]
    values: dict[str, float]


@dataclass(frozen=True)
class RefStep:
    schema: str
    args: tuple[str, ...]
    modality: str


class Reference:
    def __init__(self, domain: m.Domain, problem: m.Problem, tol: float) -> None:
        self.domain = domain
        self.problem = problem
        self.tol = tol
        self.objects = {**dict(domain.constants), **dict(problem.objects)}
        self.static_functions = domain.static_functions()

    def init(self) -> RefState:
        return RefState(
            frozenset(atom_text(a) for a in self.problem.init_atoms),
            {fluent_text(f): v for f, v in self.problem.init_values},
        )

    def instances(self, params: tuple[m.Parameter, ...], binding: dict[str, str]) -> Iterator[dict[str, str]]:
        pools = [
            sorted(o for o, t in self.objects.items() if any(self.domain.is_subtype(t, w) for w in p.types))
            for p in params
        ]
        for combo in product(*pools):
            yield {**binding, **{p.name: o for p, o in zip(params, combo, strict=True)}}

    def value(self, e: m.Expr, binding: dict[str, str], values: dict[str, float]) -> float:
        if isinstance(e, m.Number):
            return e.value
        if isinstance(e, m.FluentTerm):
            return values.get(fluent_text(e, binding), math.nan)
        args = [self.value(a, binding, values) for a in e.args]
        if e.op == "+":
            return sum(args)
        if e.op == "-":
            return -args[0] if len(args) == 1 else args[0] - args[1]
        if e.op == "*":
            return math.prod(args)
        return math.nan if args[1] == 0 or math.isnan(args[1]) else args[0] / args[1]

    def _reads_dynamic(self, e: m.Expr) -> bool:
        if isinstance(e, m.Number):
            return False
        if isinstance(e, m.FluentTerm):
            return e.function not in self.static_functions
        return any(self._reads_dynamic(a) for a in e.args)

    def holds(self, f: m.Formula, binding: dict[str, str], state: RefState, relax: bool = False) -> bool:
        """``f`` in ``state``; with ``relax``, every comparison over a changing fluent counts as true."""
        if isinstance(f, m.Literal):
            return (atom_text(f.atom, binding) in state.atoms) == f.positive
        if isinstance(f, m.Equality):
            left = binding.get(f.left.name, f.left.name)
            right = binding.get(f.right.name, f.right.name)
            return (left == right) == f.positive
        if isinstance(f, m.Comparison):
            if relax and (self._reads_dynamic(f.lhs) or self._reads_dynamic(f.rhs)):
                return True
            diff = self.value(f.lhs, binding, state.values) - self.value(f.rhs, binding, state.values)
            return not math.isnan(diff) and compare(diff, f.op, self.tol)
        if isinstance(f, m.And):
            return all(self.holds(i, binding, state, relax) for i in f.items)
        if isinstance(f, m.Or):
            return any(self.holds(i, binding, state, relax) for i in f.items)
        each = (self.holds(f.body, b, state, relax) for b in self.instances(f.parameters, binding))
        return all(each) if f.universal else any(each)

    def precondition(self, step: RefStep, state: RefState, relax: bool) -> bool:
        action = self.domain.action(step.schema)
        assert action is not None
        modality = action.modality(step.modality)
        assert modality is not None
        binding = {p.name: a for p, a in zip(action.parameters, step.args, strict=True)}
        parts: list[m.Formula] = [
            *action.preconditions,
            *action.num_preconditions,
            *modality.preconditions,
            *action.formulas,
        ]
        return all(self.holds(f, binding, state, relax) for f in parts)

    def apply(self, step: RefStep, state: RefState) -> RefState:
        action = self.domain.action(step.schema)
        assert action is not None
        modality = action.modality(step.modality)
        assert modality is not None
        binding = {p.name: a for p, a in zip(action.parameters, step.args, strict=True)}
        fired = [
            (ce, b)
            for ce in action.conditional
            for b in self.instances(ce.parameters, binding)
            if all(self.holds(c, b, state) for c in ce.condition)
        ]
        delete = {atom_text(a, binding) for a in action.delete}
        add = {atom_text(a, binding) for a in action.add}
        effects = [(e, binding) for e in (*action.num_effects, *modality.effects)]
        for ce, b in fired:
            delete |= {atom_text(a, b) for a in ce.delete}
            add |= {atom_text(a, b) for a in ce.add}
            effects.extend((e, b) for e in ce.num_effects)
        rhs = [self.value(e.expr, b, state.values) for e, b in effects]
        values = dict(state.values)
        for (e, b), r in zip(effects, rhs, strict=True):
            name = fluent_text(e.fluent, b)
            old = values.get(name, math.nan)
            values[name] = {
                "assign": r,
                "increase": old + r,
                "decrease": old - r,
                "scale-up": old * r,
                "scale-down": old / r if r != 0 else math.nan,
            }[e.op]
        return RefState(frozenset((state.atoms - delete) | add), values)

    def goal(self, state: RefState, relax: bool) -> bool:
        parts: list[m.Formula] = [*self.problem.goal, *self.problem.goal_formulas]
        return all(self.holds(f, {}, state, relax) for f in parts)


def reference_predict(ref: Reference, plan: list[RefStep]) -> tuple[str, int | None, RefState]:
    """(status, failing step or None for the goal, final state) as the predictor classifies a plan."""
    state = ref.init()
    numeric_failure: int | None = None
    failed = False
    for i, step in enumerate(plan):
        if not ref.precondition(step, state, relax=True):
            return "invalid", i, state
        if not failed and not ref.precondition(step, state, relax=False):
            numeric_failure, failed = i, True
        state = ref.apply(step, state)
    if not ref.goal(state, relax=True):
        return "invalid", None, state
    if failed:
        return "partially-valid", numeric_failure, state
    if not ref.goal(state, relax=False):
        return "partially-valid", None, state
    return "valid", None, state
