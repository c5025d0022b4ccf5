"""A direct converter between Unified Planning problems and plans and flexrr's model, task and plans.

UP → flexrr walks UP's expression trees into the lifted model of
:mod:`flexrr.lang.model` and grounds it (no PDDL text, no parse); flexrr → UP
builds UP objects from the lifted model, flattened (UP has no modalities:
one action per modality, named as ``flexrr flatten`` names them). Going back,
the modality groups are recovered by :func:`flexrr.lang.flatten.compact`, or
from the map ``flexrr flatten --map`` writes, so the repairer can reconfigure.

Anything flexrr's model cannot express raises :class:`Unsupported` with the
reason; the engines turn it into ``UNSUPPORTED_PROBLEM``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

from unified_planning import model as upm
from unified_planning import plans as upp
from unified_planning import shortcuts as ups

from flexrr.errors import FlexrrError
from flexrr.lang import model as m
from flexrr.lang.flatten import FlatteningMap, compact, flat_name, flatten
from flexrr.lang.planfile import PlanLine
from flexrr.lang.syntax import Pos
from flexrr.loading import Loaded
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, bind_plan, ipc_plan_text, ipc_step
from flexrr.task.stateio import observation_of, problem_from_observation
from flexrr.task.task import DEFAULT_TOLERANCE, Task

REQUIREMENTS = (":strips", ":typing", ":negative-preconditions", ":equality", ":numeric-fluents")
_CMP = {"<": "<", "<=": "<=", "=": "="}


class Unsupported(FlexrrError):
    """The UP problem (or plan) has something flexrr's model cannot express."""


@dataclass(frozen=True)
class Converted:
    """A UP problem as flexrr sees it: the lifted model, the grounded task, and the UP names."""

    domain: m.Domain
    problem: m.Problem
    task: Task
    up_problem: Any
    modalities: bool  # True when the modality groups were recovered (compact or a map)
    names: dict[str, tuple[str, str]]  # UP action name -> (flexrr action, modality)

    def up_name(self, action: str, modality: str) -> str:
        """The UP action of ``action`` performed in ``modality``."""
        inverse = self.__dict__.get("_inverse")
        if inverse is None:
            inverse = {target: name for name, target in self.names.items()}
            object.__setattr__(self, "_inverse", inverse)
        return str(inverse.get((action, modality), action))


# ---------------------------------------------------------------- UP expressions → model


def _name(n: str) -> str:
    return n if n.startswith("?") else f"?{n}"


#: UP variables (of quantifiers and forall effects) → their flexrr names (``?name``, renamed on a clash).
Names = Mapping[Any, str]
_NO_NAMES: Names = {}


def _term(node: Any, names: Names = _NO_NAMES) -> m.Term:
    if node.is_parameter_exp():
        return m.Term(_name(node.parameter().name))
    if node.is_object_exp():
        return m.Term(node.object().name)
    if node.is_variable_exp() and node.variable() in names:
        return m.Term(names[node.variable()])
    raise Unsupported(f"'{node}' is not an object or a parameter (object-valued fluents are not supported)")


def _number(value: Any) -> m.Number:
    number = float(Fraction(value)) if not isinstance(value, float) else value
    if not math.isfinite(number):
        raise Unsupported(f"the number {value} is not finite")
    return m.Number(number)


def _expr(node: Any, names: Names = _NO_NAMES) -> m.Expr:
    if node.is_int_constant() or node.is_real_constant():
        return _number(node.constant_value())
    if node.is_fluent_exp():
        if not node.fluent().type.is_int_type() and not node.fluent().type.is_real_type():
            raise Unsupported(f"'{node}' is not numeric")
        return m.FluentTerm(node.fluent().name, tuple(_term(a, names) for a in node.args))
    for test, op in (("is_plus", "+"), ("is_minus", "-"), ("is_times", "*"), ("is_div", "/")):
        if getattr(node, test)():
            args = tuple(_expr(a, names) for a in node.args)
            if op == "-" and len(args) > 2:
                return m.Op("-", (args[0], m.Op("+", args[1:])))
            if op == "/" and len(args) > 2:
                return m.Op("/", (args[0], m.Op("*", args[1:])))
            return args[0] if len(args) == 1 else m.Op(op, args)
    raise Unsupported(f"the expression '{node}' is not supported")


#: Truth constants inside a formula: comparisons of numbers, which grounding folds away.
_TRUE = m.Comparison("<=", m.Number(0.0), m.Number(0.0))
_FALSE = m.Comparison("<", m.Number(0.0), m.Number(0.0))


def _bind(variables: Any, names: Names, taken: frozenset[str]) -> tuple[tuple[m.Parameter, ...], Names]:
    """Quantified UP variables as typed flexrr parameters, and ``names`` extended by them.

    A variable named like an action parameter or an outer variable gets a
    suffix: flexrr's terms are names, UP's variables and parameters are not.
    """
    params: list[m.Parameter] = []
    inner = dict(names)
    used = set(taken) | set(names.values())
    for v in variables:
        if not v.type.is_user_type():
            raise Unsupported(f"the variable {v.name} ranges over {v.type}: quantifiers range over objects")
        name, k = _name(v.name), 1
        while name in used:
            name, k = f"{_name(v.name)}_{k}", k + 1
        used.add(name)
        inner[v] = name
        params.append(m.Parameter(name, (v.type.name,)))
    return tuple(params), inner


def _formula(node: Any, positive: bool, names: Names, taken: frozenset[str]) -> m.Formula:
    """``node`` (negated unless ``positive``) in negation normal form, as the PDDL checker builds it.

    ``taken`` holds the names a quantified variable must not shadow (the action's parameters).
    """

    def sub(n: Any, pos: bool = positive) -> m.Formula:
        return _formula(n, pos, names, taken)

    if node.is_not():
        return sub(node.arg(0), not positive)
    if node.is_and() or node.is_or():
        return m.junction(node.is_and() == positive, tuple(sub(a) for a in node.args))
    if node.is_implies():  # a → b is ¬a ∨ b
        return m.junction(not positive, (sub(node.arg(0), not positive), sub(node.arg(1))))
    if node.is_iff():  # a ↔ b is (a ∧ b) ∨ (¬a ∧ ¬b); ¬(a ↔ b) is (a ∧ ¬b) ∨ (¬a ∧ b)
        a, b = node.arg(0), node.arg(1)
        return m.Or(
            (
                m.junction(True, (sub(a, True), sub(b, positive))),
                m.junction(True, (sub(a, False), sub(b, not positive))),
            )
        )
    if node.is_exists() or node.is_forall():
        params, inner = _bind(node.variables(), names, taken)
        body = _formula(node.arg(0), positive, inner, taken)
        return m.Quantified(node.is_forall() == positive, params, body) if params else body
    if node.is_bool_constant():
        return _TRUE if node.bool_constant_value() == positive else _FALSE
    if node.is_fluent_exp():
        return m.Literal(m.Atom(node.fluent().name, tuple(_term(a, names) for a in node.args)), positive)
    if node.is_equals() and node.arg(0).type.is_user_type():
        return m.Equality(_term(node.arg(0), names), _term(node.arg(1), names), positive)
    if node.is_equals() or node.is_le() or node.is_lt():
        op = "=" if node.is_equals() else ("<=" if node.is_le() else "<")
        lhs, rhs = _expr(node.arg(0), names), _expr(node.arg(1), names)
        if positive:
            return m.Comparison(_CMP[op], lhs, rhs)
        if op == "=":  # x ≠ y: x < y or x > y
            return m.Or((m.Comparison("<", lhs, rhs), m.Comparison(">", lhs, rhs)))
        return m.Comparison(m.NEGATED_COMPARISON[op], lhs, rhs)
    raise Unsupported(f"the condition '{node}' is not supported")


def _conditions(
    node: Any, positive: bool = True, names: Names = _NO_NAMES, taken: frozenset[str] = frozenset()
) -> list[m.Formula]:
    """The conjuncts of ``node``: literals and comparisons where they can be, compound formulas otherwise."""
    if (node.is_and() and positive) or (node.is_or() and not positive):  # ¬(a ∨ b) is ¬a ∧ ¬b
        return [c for a in node.args for c in _conditions(a, positive, names, taken)]
    if node.is_implies() and not positive:  # ¬(a → b) is a ∧ ¬b
        return [*_conditions(node.arg(0), True, names, taken), *_conditions(node.arg(1), False, names, taken)]
    if node.is_not():
        return _conditions(node.arg(0), not positive, names, taken)
    if node.is_bool_constant():
        return [] if node.bool_constant_value() == positive else [_FALSE]
    return [_formula(node, positive, names, taken)]


def _split(
    formulas: list[m.Formula],
) -> tuple[list[m.Literal | m.Equality], list[m.Comparison], list[m.Formula]]:
    """Conjuncts as the model keeps them: literals, comparisons, and the compound rest."""
    literals = [f for f in formulas if isinstance(f, (m.Literal, m.Equality))]
    comparisons = [f for f in formulas if isinstance(f, m.Comparison)]
    compound: list[m.Formula] = [
        f for f in formulas if not isinstance(f, (m.Literal, m.Equality, m.Comparison))
    ]
    return literals, comparisons, compound


@dataclass
class _Effects:
    """An action's effects: the unconditional ones, the conditional/universal ones, and what bounds need."""

    add: list[m.Atom] = field(default_factory=list)
    delete: list[m.Atom] = field(default_factory=list)
    numeric: list[m.NumericEffect] = field(default_factory=list)
    conditional: list[m.ConditionalEffect] = field(default_factory=list)
    #: Preconditions for bounded fluents the conditional effects change (see :func:`_bound_conditions`).
    bounds: list[m.Formula] = field(default_factory=list)


def _effect(e: Any, action: Any, names: Names, into: _Effects) -> None:
    """One UP effect (its ``forall`` variables already in ``names``) added to ``into``."""
    args = tuple(_term(a, names) for a in e.fluent.args)
    if e.fluent.type.is_bool_type():
        if not e.value.is_bool_constant() or not e.is_assignment():
            raise Unsupported(f"the effect '{e}' of {action.name} assigns a non-constant truth value")
        atom = m.Atom(e.fluent.fluent().name, args)
        (into.add if e.value.bool_constant_value() else into.delete).append(atom)
        return
    if not (e.is_assignment() or e.is_increase() or e.is_decrease()):
        raise Unsupported(f"the effect '{e}' of {action.name} is not supported")
    op = "assign" if e.is_assignment() else ("increase" if e.is_increase() else "decrease")
    fluent = m.FluentTerm(e.fluent.fluent().name, args)
    into.numeric.append(m.NumericEffect(op, fluent, _expr(e.value, names)))


@dataclass
class _Group:
    """Conditional or ``forall`` effects of one action with the same variables and condition."""

    parameters: tuple[m.Parameter, ...]
    names: Names
    condition: Any  # the UP condition, None for a forall without one
    effects: _Effects


def _effects(action: Any, taken: frozenset[str]) -> _Effects:
    """The effects of ``action``; conditional and ``forall`` ones grouped by their variables and condition.

    UP evaluates every effect's condition in the state before the step, and
    applies deletions before additions, as PDDL (and flexrr's grounding) do.
    """
    out = _Effects()
    groups: dict[tuple[Any, Any], _Group] = {}
    for e in action.effects:
        if not (e.is_conditional() or e.is_forall()):
            _effect(e, action, _NO_NAMES, out)
            continue
        condition = e.condition if e.is_conditional() else None
        group = groups.get((e.forall, condition))
        if group is None:
            params, names = _bind(e.forall, _NO_NAMES, taken)
            group = groups[(e.forall, condition)] = _Group(params, names, condition, _Effects())
        _effect(e, action, group.names, group.effects)
    bounds = _effect_bounds(action)
    for g in groups.values():
        condition = () if g.condition is None else tuple(_conditions(g.condition, True, g.names, taken))
        sub = g.effects
        out.conditional.append(
            m.ConditionalEffect(
                g.parameters, condition, tuple(sub.add), tuple(sub.delete), tuple(sub.numeric)
            )
        )
        within = _bound_conditions(bounds, sub.numeric)
        if within:  # forall vars: if condition then within bounds
            guarded = m.junction(True, tuple(within))
            if g.condition is not None:
                guarded = m.junction(False, (_formula(g.condition, False, g.names, taken), guarded))
            out.bounds.append(m.Quantified(True, g.parameters, guarded) if g.parameters else guarded)
    return out


def _bounds(fluent: Any) -> tuple[float | None, float | None]:
    t = fluent.type
    if not (t.is_int_type() or t.is_real_type()):
        return None, None
    lo, hi = t.lower_bound, t.upper_bound
    return (None if lo is None else float(Fraction(lo))), (None if hi is None else float(Fraction(hi)))


def _effect_bounds(action: Any) -> dict[str, tuple[float | None, float | None]]:
    """The bounds of the types of the fluents ``action`` changes (None: unbounded on that side)."""
    return {f.name: _bounds(f) for f in {e.fluent.fluent() for e in action.effects}}


def _bound_conditions(
    bounds: Mapping[str, tuple[float | None, float | None]], effects: list[m.NumericEffect]
) -> list[m.Comparison]:
    """UP's bounded types as preconditions: the value each effect gives a bounded fluent stays in its bounds.

    UP checks the bounds as state invariants after every step; effects read
    the state before the step, so the value after is known before it.
    """
    out: list[m.Comparison] = []
    for e in effects:
        lo, hi = bounds.get(e.fluent.function, (None, None))
        if lo is None and hi is None:
            continue
        after: m.Expr = (
            e.expr if e.op == "assign" else m.Op("+" if e.op == "increase" else "-", (e.fluent, e.expr))
        )
        if lo is not None:
            out.append(m.Comparison(">=", after, m.Number(lo)))
        if hi is not None:
            out.append(m.Comparison("<=", after, m.Number(hi)))
    return out


def _action(action: Any) -> m.Action:
    if not isinstance(action, upm.InstantaneousAction):
        raise Unsupported(f"{action.name} is not an instantaneous action")
    params = []
    for p in action.parameters:
        if not p.type.is_user_type():
            raise Unsupported(f"parameter {p.name} of {action.name} is not an object")
        params.append(m.Parameter(_name(p.name), (p.type.name,)))
    taken = frozenset(p.name for p in params)
    conditions = [c for pre in action.preconditions for c in _conditions(pre, True, _NO_NAMES, taken)]
    effects = _effects(action, taken)
    conditions.extend(_bound_conditions(_effect_bounds(action), effects.numeric))
    literals, comparisons, compound = _split([*conditions, *effects.bounds])
    return m.Action(
        name=action.name,
        parameters=tuple(params),
        preconditions=tuple(literals),
        num_preconditions=tuple(comparisons),
        add=tuple(effects.add),
        delete=tuple(effects.delete),
        num_effects=tuple(effects.numeric),
        modalities=(m.Modality(m.DEFAULT_MODALITY),),
        formulas=tuple(compound),
        conditional=tuple(effects.conditional),
    )


def _signature(fluent: Any) -> m.Signature:
    params = []
    for p in fluent.signature:
        if not p.type.is_user_type():
            raise Unsupported(f"parameter {p.name} of fluent {fluent.name} is not an object")
        params.append(m.Parameter(_name(p.name), (p.type.name,)))
    return m.Signature(fluent.name, tuple(params))


def _types(problem: Any) -> tuple[tuple[str, str], ...]:
    out = []
    for t in problem.user_types:
        if t.name == "object":
            continue  # flexrr's root type
        out.append((t.name, t.father.name if t.father is not None else "object"))
    return tuple(out)


def _metric(problem: Any) -> m.Metric | None:
    for q in problem.quality_metrics:
        if q.is_minimize_expression_on_final_state():
            return m.Metric("minimize", _expr(q.expression))
        if q.is_maximize_expression_on_final_state():
            return m.Metric("maximize", _expr(q.expression))
    return None  # plan length and action costs: flexrr's planner does not optimise them


def _init(problem: Any) -> tuple[list[m.Atom], list[tuple[m.FluentTerm, float]]]:
    atoms: list[m.Atom] = []
    values: list[tuple[m.FluentTerm, float]] = []
    defaults = problem.fluents_defaults
    if all(v.is_bool_constant() and not v.bool_constant_value() for v in defaults.values()):
        init = problem.explicit_initial_values  # false by default, or undefined: the explicit values say all
    else:
        try:
            init = problem.initial_values  # every grounding, defaults filled in
        except Exception:  # a fluent without a default and without a value: take the explicit ones
            init = problem.explicit_initial_values
    for fexp, value in init.items():
        args = tuple(_term(a) for a in fexp.args)
        if fexp.type.is_bool_type():
            if value.bool_constant_value():
                atoms.append(m.Atom(fexp.fluent().name, args))
            continue
        if not (value.is_int_constant() or value.is_real_constant()):
            continue  # an undefined numeric value
        number = _number(value.constant_value()).value
        lo, hi = _bounds(fexp.fluent())
        if (lo is not None and number < lo) or (hi is not None and number > hi):
            raise Unsupported(f"the initial value {number:g} of {fexp} is outside its type's bounds")
        values.append((m.FluentTerm(fexp.fluent().name, args), number))
    return atoms, values


def _check_undefined(task: Task) -> None:
    """UP makes a step that reads an undefined value inapplicable; flexrr's predictor would carry it on."""
    undefined = {i for i, v in enumerate(task.init.values) if math.isnan(v)}
    if not undefined:
        return
    for action in task.actions:
        effects = [e for mod in action.modalities for e in mod.effects]
        effects += [e for c in action.conditional for e in c.effects]
        for e in effects:
            if e.expr.fluents() & undefined or (e.op != "assign" and e.target in undefined):
                raise Unsupported(
                    f"{action.name} reads {task.fluents[e.target] if e.target in undefined else 'a fluent'} "
                    "that the initial state leaves undefined (UP and flexrr differ on such steps)"
                )


def check_kind(problem: Any) -> None:
    """Raise Unsupported unless ``problem`` is an action-based problem with no time, processes or hierarchy."""
    if not isinstance(problem, upm.Problem) or type(problem) is not upm.Problem:
        raise Unsupported(f"a {type(problem).__name__} is not a classical or numeric planning problem")
    from flexrr.up.kind import unsupported_features

    bad = unsupported_features(problem.kind)
    if bad:
        raise Unsupported("unsupported features: " + ", ".join(bad))


def lift(problem: Any) -> tuple[m.Domain, m.Problem]:
    """The UP problem as flexrr's lifted, plain (one modality per action) domain and problem."""
    check_kind(problem)
    for f in problem.fluents:
        if not (f.type.is_bool_type() or f.type.is_int_type() or f.type.is_real_type()):
            raise Unsupported(f"fluent {f.name} has type {f.type}: only truth values and numbers")
    predicates = tuple(_signature(f) for f in problem.fluents if f.type.is_bool_type())
    functions = tuple(_signature(f) for f in problem.fluents if not f.type.is_bool_type())
    name = problem.name or "up-problem"
    domain = m.Domain(
        name=name,
        requirements=REQUIREMENTS,
        types=_types(problem),
        constants=(),
        predicates=predicates,
        functions=functions,
        actions=tuple(_action(a) for a in problem.actions),
        path=f"<UP problem {name}>",
    )
    atoms, values = _init(problem)
    goal = [c for g in problem.goals for c in _conditions(g)]
    compound = _split(goal)[2]
    prob = m.Problem(
        name=name,
        domain_name=name,
        objects=tuple((o.name, o.type.name) for o in problem.all_objects),
        init_atoms=tuple(atoms),
        init_values=tuple(values),
        goal=tuple(c for c in goal if isinstance(c, (m.Literal, m.Equality, m.Comparison))),
        metric=_metric(problem),
        path=f"<UP problem {name}>",
        goal_formulas=tuple(compound),
    )
    return domain, prob


def regroup(domain: m.Domain, modality_map: Mapping[str, tuple[str, str]] | None = None) -> m.Domain:
    """Recover the MMAs of a flattened domain: by ``modality_map`` (flat → (action, modality)) or by compacting."""
    if modality_map is None:
        return compact(domain)
    groups: dict[str, list[tuple[m.Action, str]]] = {}
    order: list[m.Action | str] = []  # the domain's order: an MMA where its first modality was
    for a in domain.actions:
        target = modality_map.get(a.name)
        if target is None:
            order.append(a)
            continue
        if target[0] not in groups:
            order.append(target[0])
        groups.setdefault(target[0], []).append((a, target[1]))
    kept = [item if isinstance(item, m.Action) else _merge(item, groups[item]) for item in order]
    return m.Domain(
        domain.name,
        (*domain.requirements, ":multi-modality"),
        domain.types,
        domain.constants,
        domain.predicates,
        domain.functions,
        tuple(kept),
        domain.path,
    )


def _merge(mma: str, members: list[tuple[m.Action, str]]) -> m.Action:
    """Plain actions (with the same parameters and propositional part) as the modalities of one MMA."""
    first = members[0][0]
    modalities = []
    for a, mod in members:
        if [(p.name, p.types) for p in a.parameters] != [(p.name, p.types) for p in first.parameters]:
            raise Unsupported(f"{a.name} and {first.name} cannot be modalities of {mma}: parameters differ")
        if (a.preconditions, a.add, a.delete) != (first.preconditions, first.add, first.delete):
            raise Unsupported(
                f"{a.name} and {first.name} cannot be modalities of {mma}: propositional parts differ"
            )
        if (a.formulas, a.conditional) != (first.formulas, first.conditional):
            raise Unsupported(
                f"{a.name} and {first.name} cannot be modalities of {mma}: their compound preconditions or "
                "conditional effects differ (the modalities of an action share them)"
            )
        modalities.append(m.Modality(mod, a.num_preconditions, a.num_effects))
    return m.Action(
        name=mma,
        parameters=first.parameters,
        preconditions=first.preconditions,
        num_preconditions=(),
        add=first.add,
        delete=first.delete,
        num_effects=(),
        modalities=tuple(modalities),
        formulas=first.formulas,
        conditional=first.conditional,
    )


def read_modality_map(path: str | Path) -> dict[str, tuple[str, str]]:
    """The JSON map ``flexrr flatten --map`` writes: ``{flat: {"action": a, "modality": m}}``."""
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise Unsupported(f"cannot read the modality map {path}: {exc}") from None
    if not isinstance(doc, dict):
        raise Unsupported(f"{path}: the modality map must be a JSON object")
    out: dict[str, tuple[str, str]] = {}
    for flat, entry in doc.items():
        if not (isinstance(entry, dict) and isinstance(entry.get("action"), str)):
            raise Unsupported(f"{path}: entry {flat!r} needs an 'action' and a 'modality'")
        out[str(flat)] = (entry["action"], str(entry.get("modality", m.DEFAULT_MODALITY)))
    return out


def from_up(
    problem: Any,
    *,
    modalities: bool | Mapping[str, tuple[str, str]] = False,
    tolerance: float = DEFAULT_TOLERANCE,
) -> Converted:
    """Ground a UP problem into a flexrr task; ``modalities``: recover MMAs (True: by compacting; a map)."""
    plain, prob = lift(problem)
    grouped = modalities is not False
    domain = plain
    names = {a.name: (a.name, m.DEFAULT_MODALITY) for a in plain.actions}
    if grouped:
        given = None if modalities is True else modalities
        domain = regroup(plain, given)  # type: ignore[arg-type]
        names = _group_names(plain, domain)
    task = ground(domain, prob, tolerance=tolerance)
    _check_undefined(task)
    return Converted(domain, prob, task, problem, grouped, names)


def _group_names(plain: m.Domain, grouped: m.Domain) -> dict[str, tuple[str, str]]:
    """Each plain action's (MMA, modality) in ``grouped`` (names as compact and flatten --map give them)."""
    out: dict[str, tuple[str, str]] = {}
    for a in grouped.actions:
        for mod in a.modalities:
            for candidate in (flat_name(a, mod.name), mod.name, a.name):
                if candidate in out:
                    continue
                if plain.action(candidate) is not None:
                    out[candidate] = (a.name, mod.name)
                    break
    missing = [a.name for a in plain.actions if a.name not in out]
    if missing:
        raise Unsupported(f"cannot tell which modality {missing[0]} is")
    return out


# ---------------------------------------------------------------- plans


def plan_lines(up_plan: Any, names: Mapping[str, tuple[str, str]] | None = None) -> list[PlanLine]:
    """A UP sequential plan as plan lines (``names``: UP action → (flexrr action, modality))."""
    if not isinstance(up_plan, upp.SequentialPlan):
        raise Unsupported(f"a {type(up_plan).__name__} is not a sequential plan")
    lines = []
    for k, ai in enumerate(up_plan.actions):
        args = []
        for p in ai.actual_parameters:
            if not p.is_object_exp():
                raise Unsupported(f"step {k + 1} {ai}: parameter {p} is not an object")
            args.append(p.object().name)
        target = (names or {}).get(ai.action.name)
        if target is None:
            lines.append(PlanLine(ai.action.name, tuple(args), None, Pos(k + 1, 1)))
        else:
            modality = None if target[1] == m.DEFAULT_MODALITY else target[1]
            lines.append(PlanLine(target[0], tuple(args), modality, Pos(k + 1, 1)))
    return lines


def plan_from_up(converted: Converted, up_plan: Any) -> Plan:
    """Bind a UP sequential plan to the converted task (raises InputError for a plan of another problem)."""
    return bind_plan(converted.task, plan_lines(up_plan, converted.names), "<UP plan>")


def plan_to_up(converted: Converted, plan: Plan) -> Any:
    """A flexrr plan as a UP sequential plan of the converted UP problem (its own, flattened, actions)."""
    up_problem = converted.up_problem
    objects = {o.name: o for o in up_problem.all_objects}
    actions = []
    for step in plan:
        action = up_problem.action(converted.up_name(step.action.schema, step.modality.name))
        actions.append(upp.ActionInstance(action, tuple(objects[a] for a in step.action.args)))
    return upp.SequentialPlan(actions)


# ---------------------------------------------------------------- model → UP


def _up_type(types: dict[str, Any], parents: dict[str, str], rooted: bool, name: str) -> Any:
    """The UP user type ``name``; ``rooted``: ``object`` is a type of its own, the root of the others."""
    if name not in types:
        parent = parents.get(name, "object")
        top = name == "object" or (parent == "object" and not rooted)
        types[name] = ups.UserType(name, None if top else _up_type(types, parents, rooted, parent))
    return types[name]


class _ToUp:
    """Builds a UP problem from a flattened lifted domain and a problem."""

    def __init__(self, domain: m.Domain, problem: m.Problem) -> None:
        self.domain = domain
        objects = [*domain.constants, *problem.objects]
        used = {t for _, t in objects} | {t for a in domain.actions for p in a.parameters for t in p.types}
        used |= {self._common(p.types) for s in (*domain.predicates, *domain.functions) for p in s.parameters}
        self.parents = dict(domain.types)
        self.rooted = "object" in used
        self.types: dict[str, Any] = {}
        self.up = ups.Problem(problem.name)
        self.fluents: dict[str, Any] = {}
        for sig in domain.predicates:
            self.fluents[sig.name] = ups.Fluent(
                sig.name, ups.BoolType(), **self._params(sig.parameters, True)
            )
        for sig in domain.functions:
            self.fluents[sig.name] = ups.Fluent(
                sig.name, ups.RealType(), **self._params(sig.parameters, True)
            )
        for f in self.fluents.values():
            self.up.add_fluent(f, default_initial_value=False if f.type.is_bool_type() else None)
        self.objects = {n: ups.Object(n, self.type(t)) for n, t in objects}
        self.up.add_objects(self.objects.values())

    def type(self, name: str) -> Any:
        return _up_type(self.types, self.parents, self.rooted, name)

    def _common(self, types: tuple[str, ...]) -> str:
        """The nearest type every one of ``types`` is a subtype of (``object`` at worst)."""
        current: str | None = types[0]
        seen: set[str] = set()
        while current is not None and current not in seen:
            if all(self.domain.is_subtype(t, current) for t in types):
                return current
            seen.add(current)
            current = dict(self.domain.types).get(current, "object" if current != "object" else None)
        return "object"

    def _params(self, params: tuple[m.Parameter, ...], widen: bool = False) -> dict[str, Any]:
        """UP parameters; ``widen``: a fluent's ``(either a b)`` becomes their common supertype (no union in UP)."""
        out = {}
        for p in params:
            if len(p.types) != 1 and not widen:
                raise Unsupported(f"parameter {p.name} has the type (either {' '.join(p.types)})")
            out[p.name.lstrip("?")] = self.type(self._common(p.types))
        return out

    def term(self, t: m.Term, scope: dict[str, Any]) -> Any:
        return scope[t.name.lstrip("?")] if t.is_variable else ups.ObjectExp(self.objects[t.name])

    def expr(self, e: m.Expr, scope: dict[str, Any]) -> Any:
        em = self.up.environment.expression_manager
        if isinstance(e, m.Number):
            v = e.value
            return em.Int(int(v)) if v == int(v) else em.Real(Fraction(v))
        if isinstance(e, m.FluentTerm):
            return self.fluents[e.function](*(self.term(t, scope) for t in e.args))
        args = [self.expr(a, scope) for a in e.args]
        if e.op == "-" and len(args) == 1:
            return em.Minus(0, args[0])
        return {"+": em.Plus, "-": em.Minus, "*": em.Times, "/": em.Div}[e.op](*args)

    def condition(self, c: m.Condition, scope: dict[str, Any]) -> Any:
        em = self.up.environment.expression_manager
        if isinstance(c, m.Literal):
            atom = self.fluents[c.atom.predicate](*(self.term(t, scope) for t in c.atom.args))
            return atom if c.positive else em.Not(atom)
        if isinstance(c, m.Equality):
            eq = em.Equals(self.term(c.left, scope), self.term(c.right, scope))
            return eq if c.positive else em.Not(eq)
        lhs, rhs = self.expr(c.lhs, scope), self.expr(c.rhs, scope)
        build = {"<": em.LT, "<=": em.LE, "=": em.Equals, ">=": em.GE, ">": em.GT}[c.op]
        return build(lhs, rhs)

    def formula(self, f: m.Formula, scope: dict[str, Any]) -> Any:
        """A formula in negation normal form as a UP expression (quantified variables as UP variables)."""
        em = self.up.environment.expression_manager
        if isinstance(f, (m.Literal, m.Equality, m.Comparison)):
            return self.condition(f, scope)
        if isinstance(f, (m.And, m.Or)):
            return (em.And if isinstance(f, m.And) else em.Or)(*(self.formula(i, scope) for i in f.items))
        variables, inner = self.variables(f.parameters, scope)
        return (em.Forall if f.universal else em.Exists)(self.formula(f.body, inner), *variables)

    def variables(
        self, params: tuple[m.Parameter, ...], scope: dict[str, Any]
    ) -> tuple[list[Any], dict[str, Any]]:
        """UP variables for the parameters of a ``forall``/``exists``, and ``scope`` with them."""
        variables = []
        inner = dict(scope)
        for p in params:
            if len(p.types) != 1:
                raise Unsupported(f"the variable {p.name} has the type (either {' '.join(p.types)})")
            v = ups.Variable(p.name.lstrip("?"), self.type(p.types[0]))
            variables.append(v)
            inner[p.name.lstrip("?")] = v
        return variables, inner

    def effect(
        self, act: Any, e: m.NumericEffect, scope: dict[str, Any], when: Any, forall: list[Any]
    ) -> None:
        """A numeric effect on ``act`` (conditional on ``when``, universal over ``forall``)."""
        em = self.up.environment.expression_manager
        target = self.expr(e.fluent, scope)
        value = self.expr(e.expr, scope)
        if e.op == "increase":
            act.add_increase_effect(target, value, when, forall)
        elif e.op == "decrease":
            act.add_decrease_effect(target, value, when, forall)
        else:
            if e.op != "assign":
                value = em.Times(target, value if e.op == "scale-up" else em.Div(1, value))
            act.add_effect(target, value, when, forall)

    def effects(
        self,
        act: Any,
        parts: tuple[tuple[m.Atom, ...], tuple[m.Atom, ...], tuple[m.NumericEffect, ...]],
        scope: dict[str, Any],
        when: Any = True,
        forall: tuple[Any, ...] = (),
    ) -> None:
        """Deletions, additions and numeric effects on ``act`` (UP applies additions after deletions)."""
        add, delete, numeric = parts
        for value, atoms in ((False, delete), (True, add)):
            for atom in atoms:
                fluent = self.fluents[atom.predicate](*(self.term(t, scope) for t in atom.args))
                act.add_effect(fluent, value, when, list(forall))
        for e in numeric:
            self.effect(act, e, scope, when, list(forall))

    def action(self, a: m.Action) -> Any:
        if a.over_all:
            raise Unsupported(
                f"{a.name} has invariants (:condition (over all ...)); UP's actions here are instantaneous"
            )
        act = ups.InstantaneousAction(a.name, **self._params(a.parameters))
        scope = {p.name: act.parameter(p.name) for p in act.parameters}
        for c in (*a.preconditions, *a.num_preconditions, *a.formulas):
            act.add_precondition(self.formula(c, scope))
        self.effects(act, (a.add, a.delete, a.num_effects), scope)
        em = self.up.environment.expression_manager
        for ce in a.conditional:
            forall, inner = self.variables(ce.parameters, scope)
            when = em.And(*(self.formula(f, inner) for f in ce.condition))
            self.effects(act, (ce.add, ce.delete, ce.num_effects), inner, when, tuple(forall))
        return act


def _declared(e: m.Expr, fluents: Mapping[str, Any]) -> bool:
    """True when every fluent of ``e`` is declared (a metric over ``total-time`` is not: UP has no such fluent)."""
    if isinstance(e, m.Number):
        return True
    if isinstance(e, m.FluentTerm):
        return e.function in fluents
    return all(_declared(a, fluents) for a in e.args)


def to_up(domain: m.Domain, problem: m.Problem) -> tuple[Any, FlatteningMap]:
    """A UP problem for an MMA domain and problem (flattened), and the map back to the modalities."""
    flat, fmap = flatten(domain)
    build = _ToUp(flat, problem)
    for a in flat.actions:
        build.up.add_action(build.action(a))
    for atom in problem.init_atoms:
        build.up.set_initial_value(
            build.fluents[atom.predicate](*(build.term(t, {}) for t in atom.args)), True
        )
    for fluent, value in problem.init_values:
        build.up.set_initial_value(build.expr(fluent, {}), build.expr(m.Number(value), {}))
    for c in (*problem.goal, *problem.goal_formulas):
        build.up.add_goal(build.formula(c, {}))
    if problem.metric is not None and _declared(problem.metric.expr, build.fluents):
        expr = build.expr(problem.metric.expr, {})
        metric = (
            upm.metrics.MinimizeExpressionOnFinalState(expr)
            if problem.metric.direction == "minimize"
            else upm.metrics.MaximizeExpressionOnFinalState(expr)
        )
        build.up.add_quality_metric(metric)
    return build.up, fmap


def loaded_to_up(loaded: Loaded) -> tuple[Any, Any, FlatteningMap]:
    """What :func:`flexrr.load` loaded, in UP: the problem from the loaded state (an observed one when given,
    so its initial state is the observation), the plan (``None`` without one), and the flattening map."""
    problem = loaded.problem
    if loaded.state_path is not None:
        problem = problem_from_observation(problem, observation_of(loaded.task, loaded.state))
    up_problem, fmap = to_up(loaded.domain, problem)
    return up_problem, (None if loaded.plan is None else steps_to_up(up_problem, loaded.plan)), fmap


def steps_to_up(up_problem: Any, steps: Plan) -> Any:
    """Bound flexrr steps as a UP sequential plan of the flattened ``up_problem`` (IPC names)."""
    objects = {o.name: o for o in up_problem.all_objects}
    actions = []
    for step in steps:
        name = ipc_step(step)[1:-1].split(" ")[0]
        actions.append(
            upp.ActionInstance(up_problem.action(name), tuple(objects[a] for a in step.action.args))
        )
    return upp.SequentialPlan(actions)


__all__ = [
    "Converted",
    "Unsupported",
    "flat_name",
    "from_up",
    "ipc_plan_text",
    "ipc_step",
    "lift",
    "loaded_to_up",
    "plan_from_up",
    "plan_lines",
    "plan_to_up",
    "read_modality_map",
    "regroup",
    "steps_to_up",
    "to_up",
]
