"""Grounding: from the typed model to a :class:`~flexrr.task.task.Task`.

Only reachable ground actions are kept: a fixpoint over the propositional
part (delete effects and numeric conditions ignored, the usual relaxation)
enumerates the bindings of each schema by joining its positive preconditions
against the atoms reached so far. Static atoms (no action changes their
predicate) and static fluents (no effect assigns their function) are folded
away: a false static precondition prunes the binding, a static fluent becomes
a number, and a modality whose numeric condition becomes a false constant is
pruned (§5.4.1). :func:`ground_step` grounds one action on demand, keeping
the reasons it cannot run, so that a plan naming it can be reported on.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from itertools import product

from flexrr.deadline import Deadline
from flexrr.errors import InputError
from flexrr.lang import model as m
from flexrr.lang.parse import section_position
from flexrr.lang.write import (
    atom_text,
    condition_text,
    conditional_text,
    effect_text,
    fluent_text,
    formula_text,
)
from flexrr.task import expr as x
from flexrr.task.task import (
    DEFAULT_TOLERANCE,
    Clause,
    Conjunct,
    Goal,
    GroundAction,
    GroundConditional,
    GroundModality,
    State,
    Task,
)

#: At most this many alternatives in the disjunctive normal form of one ground condition.
MAX_ALTERNATIVES = 4096

# One alternative while grounding: atoms true, atoms false, numeric conditions.
_Option = tuple[frozenset[int], frozenset[int], tuple[x.NumCondition, ...]]
_TRUE: list[_Option] = [(frozenset(), frozenset(), ())]


class TooLarge(Exception):
    """A condition whose disjunctive normal form has more than :data:`MAX_ALTERNATIVES` alternatives."""


def _product(left: list[_Option], right: list[_Option]) -> list[_Option]:
    """The conjunction of two disjunctions (contradictory alternatives dropped)."""
    out: dict[_Option, None] = {}
    for lp, ln, lc in left:
        for rp, rn, rc in right:
            pos, neg = lp | rp, ln | rn
            if pos & neg:
                continue
            out[(pos, neg, lc + tuple(c for c in rc if c not in lc))] = None
            if len(out) > MAX_ALTERNATIVES:
                raise TooLarge
    return list(out)


def _union(parts: list[list[_Option]]) -> list[_Option]:
    """The disjunction of disjunctions; an alternative that always holds absorbs the rest."""
    out: dict[_Option, None] = {}
    for options in parts:
        for option in options:
            if not option[0] and not option[1] and not option[2]:
                return _TRUE
            out[option] = None
    if len(out) > MAX_ALTERNATIVES:
        raise TooLarge
    return list(out)


def _is_true(options: list[_Option]) -> bool:
    return any(not p and not n and not c for p, n, c in options)


class _Undefined(Exception):
    def __init__(self, fluent: str) -> None:
        super().__init__(fluent)
        self.fluent = fluent


def ground_name(name: str, args: tuple[str, ...]) -> str:
    """``(name a b)``: how ground atoms, fluents and actions are written."""
    return f"({name} {' '.join(args)})" if args else f"({name})"


@dataclass
class _Context:
    """Everything compiling a binding needs: statics, object types and the id tables."""

    domain: m.Domain
    problem: m.Problem
    static_predicates: frozenset[str]
    static_functions: frozenset[str]
    objects_of_type: dict[str, frozenset[str]]
    static_true: set[str]
    static_values: dict[str, float]
    init_values: dict[str, float]
    atom_ids: dict[str, int] = field(default_factory=dict)
    fluent_ids: dict[str, int] = field(default_factory=dict)
    create: bool = True  # False when grounding one step against a finished task
    tolerance: float = DEFAULT_TOLERANCE

    def atom_id(self, name: str) -> int | None:
        aid = self.atom_ids.get(name)
        if aid is None and self.create:
            aid = self.atom_ids[name] = len(self.atom_ids)
        return aid

    def fluent_id(self, name: str) -> int | None:
        fid = self.fluent_ids.get(name)
        if fid is None and self.create:
            fid = self.fluent_ids[name] = len(self.fluent_ids)
        return fid

    # ---------------------------------------------------------------- expressions
    def bind(self, terms: tuple[m.Term, ...], binding: dict[str, str]) -> tuple[str, ...]:
        return tuple(binding[t.name] if t.is_variable else t.name for t in terms)

    def compile(self, e: m.Expr, binding: dict[str, str]) -> x.NumExpr:
        if isinstance(e, m.Number):
            return x.Linear(e.value)
        if isinstance(e, m.FluentTerm):
            name = ground_name(e.function, self.bind(e.args, binding))
            if e.function in self.static_functions:
                if name not in self.static_values:
                    raise _Undefined(name)
                return x.Linear(self.static_values[name])
            fid = self.fluent_id(name)
            if fid is None:
                raise _Undefined(name)
            return x.Linear(0.0, ((fid, 1.0),))
        args = [self.compile(a, binding) for a in e.args]
        if e.op == "+":
            result = args[0]
            for a in args[1:]:
                result = x.add(result, a)
            return result
        if e.op == "-":
            if len(args) == 1:
                return x.scale(args[0], -1.0)
            return x.add(args[0], x.scale(args[1], -1.0))
        if e.op == "*":
            result = args[0]
            for a in args[1:]:
                result = x.multiply(result, a)
            return result
        return x.divide(args[0], args[1])

    def condition(self, c: m.Comparison, binding: dict[str, str]) -> x.NumCondition:
        diff = x.add(self.compile(c.lhs, binding), x.scale(self.compile(c.rhs, binding), -1.0))
        return x.NumCondition(diff, c.op, condition_text(c, binding))

    def effect(self, e: m.NumericEffect, binding: dict[str, str]) -> x.NumEffect:
        target = ground_name(e.fluent.function, self.bind(e.fluent.args, binding))
        fid = self.fluent_id(target)
        if fid is None:
            raise _Undefined(target)
        expr = self.compile(e.expr, binding)
        if e.op == "scale-down" and isinstance(expr, x.Linear) and expr.is_constant and expr.const == 0:
            raise ZeroDivisionError(effect_text(e, binding))
        return x.NumEffect(x.EffectOp(e.op), fid, expr, effect_text(e, binding))

    # ---------------------------------------------------------------- formulas
    def instances(self, params: tuple[m.Parameter, ...], binding: dict[str, str]) -> Iterator[dict[str, str]]:
        """``binding`` extended by every assignment of objects of the right types to ``params``."""
        domains = [
            sorted(frozenset().union(*(self.objects_of_type.get(t, frozenset()) for t in p.types)))
            for p in params
        ]
        for combo in product(*domains):
            yield {**binding, **{p.name: o for p, o in zip(params, combo, strict=True)}}

    def dnf(self, f: m.Formula, binding: dict[str, str]) -> list[_Option]:
        """The ground formula in disjunctive normal form, static facts folded ([]: it can never hold)."""
        if isinstance(f, m.Literal):
            if f.atom.predicate in self.static_predicates:
                return _TRUE if self.literal_holds_static(f, binding) else []
            aid = self.atom_id(atom_text(f.atom, binding))
            if aid is None:
                return [] if f.positive else _TRUE
            one = frozenset((aid,))
            return [(one, frozenset(), ())] if f.positive else [(frozenset(), one, ())]
        if isinstance(f, m.Equality):
            return _TRUE if self.literal_holds_static(f, binding) else []
        if isinstance(f, m.Comparison):
            try:
                cond = self.condition(f, binding)
            except (_Undefined, ZeroDivisionError):
                return []
            if isinstance(cond.expr, x.Linear) and cond.expr.is_constant:
                return _TRUE if cond.holds((), self.tolerance) else []
            return [(frozenset(), frozenset(), (cond,))]
        if isinstance(f, m.Quantified):
            parts = (self.dnf(f.body, b) for b in self.instances(f.parameters, binding))
            return self._conjoin(parts) if f.universal else _union(list(parts))
        if isinstance(f, m.And):
            return self._conjoin(self.dnf(i, binding) for i in f.items)
        return _union([self.dnf(i, binding) for i in f.items])

    def _conjoin(self, parts: Iterator[list[_Option]]) -> list[_Option]:
        result = _TRUE
        for options in parts:
            result = _product(result, options)
            if not result:
                return []
        return result

    def formulas(
        self, formulas: tuple[m.Formula, ...], binding: dict[str, str], blocked: list[str]
    ) -> tuple[_Option, list[Clause]] | None:
        """Ground compound conditions: the conjunctive part they add, and the real disjunctions.

        None when one can never hold (its text is added to ``blocked``).
        """
        pos: frozenset[int] = frozenset()
        neg: frozenset[int] = frozenset()
        numeric: tuple[x.NumCondition, ...] = ()
        clauses: list[Clause] = []
        for f in formulas:
            options = self.dnf(f, binding)
            if not options:
                blocked.append(f"{formula_text(f, binding)} can never hold")
                return None
            if _is_true(options):
                continue
            if len(options) == 1:
                pos, neg, numeric = pos | options[0][0], neg | options[0][1], numeric + options[0][2]
            else:
                clauses.append(Clause(tuple(Conjunct(*o) for o in options), formula_text(f, binding)))
        return (pos, neg, numeric), clauses

    def conditionals(
        self, action: m.Action, binding: dict[str, str]
    ) -> tuple[list[GroundConditional], GroundConditional]:
        """The action's conditional effects, and the part of them that always fires (one merged effect)."""
        out: list[GroundConditional] = []
        always_add: set[int] = set()
        always_delete: set[int] = set()
        always_effects: list[x.NumEffect] = []
        for ce in action.conditional:
            for b in self.instances(ce.parameters, binding):
                options = self._conjoin(self.dnf(f, b) for f in ce.condition)
                if not options:
                    continue
                gc = self.conditional(ce, b, options)
                if _is_true(options) and not gc.undefined:
                    always_add |= gc.add
                    always_delete |= gc.delete
                    always_effects.extend(gc.effects)
                else:
                    out.append(gc)
        always = GroundConditional(
            (), frozenset(always_add), frozenset(always_delete), tuple(always_effects), ""
        )
        return out, always

    def conditional(
        self, ce: m.ConditionalEffect, binding: dict[str, str], options: list[_Option]
    ) -> GroundConditional:
        add: set[int] = set()
        delete: set[int] = set()
        for atoms, into in ((ce.add, add), (ce.delete, delete)):
            for a in atoms:
                aid = self.atom_id(atom_text(a, binding))
                if aid is not None:
                    into.add(aid)
        effects: list[x.NumEffect] = []
        undefined: list[str] = []
        for e in ce.num_effects:
            try:
                effects.append(self.effect(e, binding))
            except _Undefined as exc:
                undefined.append(exc.fluent)
            except ZeroDivisionError:
                undefined.append(f"{effect_text(e, binding)} divides by zero")
        condition = () if _is_true(options) else tuple(Conjunct(*o) for o in options)
        return GroundConditional(
            condition,
            frozenset(add),
            frozenset(delete),
            tuple(effects),
            conditional_text(ce, binding),
            tuple(undefined),
        )

    # ---------------------------------------------------------------- actions
    def modality(
        self,
        action: m.Action,
        mod: m.Modality,
        binding: dict[str, str],
        tol: float,
        extra: tuple[tuple[x.NumCondition, ...], tuple[x.NumEffect, ...]] = ((), ()),
    ) -> tuple[GroundModality, bool]:
        """Compile one modality; the flag says whether it can ever run."""
        conditions: list[x.NumCondition] = []
        effects: list[x.NumEffect] = []
        blocked: list[str] = []
        possible = True
        try:
            for c in (*action.num_preconditions, *mod.preconditions):
                cond = self.condition(c, binding)
                if isinstance(cond.expr, x.Linear) and cond.expr.is_constant:
                    if cond.holds((), tol):
                        continue
                    possible = False
                conditions.append(cond)
            conditions.extend(extra[0])
            for e in (*action.num_effects, *mod.effects):
                effects.append(self.effect(e, binding))
            effects.extend(extra[1])
        except _Undefined as exc:
            blocked.append(f"reads {exc.fluent}, which is undefined")
        except ZeroDivisionError:
            blocked.append("divides by zero")
        possible = possible and not blocked
        return GroundModality(mod.name, tuple(conditions), tuple(effects), tuple(blocked)), possible

    def literal_holds_static(self, lit: m.Literal | m.Equality, binding: dict[str, str]) -> bool:
        if isinstance(lit, m.Equality):
            left = binding[lit.left.name] if lit.left.is_variable else lit.left.name
            right = binding[lit.right.name] if lit.right.is_variable else lit.right.name
            return (left == right) == lit.positive
        name = ground_name(lit.atom.predicate, self.bind(lit.atom.args, binding))
        return (name in self.static_true) == lit.positive

    def over_all(
        self, action: m.Action, binding: dict[str, str], blocked: list[str]
    ) -> tuple[set[int], set[int], list[x.NumCondition]]:
        """The action's over all conditions: atoms true, atoms false, numeric (what cannot hold: ``blocked``)."""
        over_pos: set[int] = set()
        over_neg: set[int] = set()
        over_num: list[x.NumCondition] = []
        for c in action.over_all:
            if isinstance(c, m.Comparison):
                try:
                    over_num.append(self.condition(c, binding))
                except (_Undefined, ZeroDivisionError):
                    blocked.append(f"over all {condition_text(c, binding)} cannot be evaluated")
            elif isinstance(c, m.Equality) or c.atom.predicate in self.static_predicates:
                if not self.literal_holds_static(c, binding):
                    blocked.append(f"over all {condition_text(c, binding)} is false")
            else:
                aid = self.atom_id(atom_text(c.atom, binding))
                if aid is not None:
                    (over_pos if c.positive else over_neg).add(aid)
        return over_pos, over_neg, over_num

    def action(
        self, action: m.Action, args: tuple[str, ...], strict: bool, tol: float
    ) -> GroundAction | None:
        """Ground ``action`` with ``args``; ``strict`` drops what can never run instead of explaining it."""
        binding = {p.name: a for p, a in zip(action.parameters, args, strict=True)}
        blocked: list[str] = []
        pre_pos: set[int] = set()
        pre_neg: set[int] = set()
        for lit in action.preconditions:
            if isinstance(lit, m.Equality) or lit.atom.predicate in self.static_predicates:
                if not self.literal_holds_static(lit, binding):
                    if strict:
                        return None
                    blocked.append(condition_text(lit, binding))
                continue
            name = atom_text(lit.atom, binding)
            aid = self.atom_id(name)
            if aid is None:
                if lit.positive:
                    blocked.append(f"{name} can never hold")
                continue
            (pre_pos if lit.positive else pre_neg).add(aid)
        compound = self.formulas(action.formulas, binding, blocked)
        if compound is None and strict:
            return None
        (more_pos, more_neg, more_num), clauses = compound if compound is not None else (_TRUE[0], [])
        pre_pos |= more_pos
        pre_neg |= more_neg
        if pre_pos & pre_neg:
            if strict:
                return None
            blocked.append("needs an atom both true and false")
        conditional, always = self.conditionals(action, binding) if action.conditional else ([], _ALWAYS)
        add: set[int] = set(always.add)
        delete: set[int] = set(always.delete)
        for atoms, into in ((action.add, add), (action.delete, delete)):
            for a in atoms:
                aid = self.atom_id(atom_text(a, binding))
                if aid is not None:
                    into.add(aid)
                elif into is add and not blocked:
                    blocked.append(f"makes {atom_text(a, binding)} true, which no reachable state has")
        modalities: list[GroundModality] = []
        for mod in action.modalities:
            gm, possible = self.modality(action, mod, binding, tol, (more_num, always.effects))
            if possible or not strict:
                modalities.append(gm)
        if not modalities:
            return None
        over_pos, over_neg, over_num = self.over_all(action, binding, blocked)
        return GroundAction(
            name=ground_name(action.name, args),
            schema=action.name,
            args=args,
            pre_pos=frozenset(pre_pos),
            pre_neg=frozenset(pre_neg),
            add=frozenset(add),
            delete=frozenset(delete - add),  # PDDL: an atom both added and deleted ends true
            modalities=tuple(modalities),
            blocked=tuple(blocked),
            over_all_pos=frozenset(over_pos),
            over_all_neg=frozenset(over_neg),
            over_all_num=tuple(over_num),
            clauses=tuple(clauses),
            conditional=tuple(conditional),
        )


_ALWAYS = GroundConditional((), frozenset(), frozenset(), (), "")


@dataclass
class _Join:
    """How to enumerate the bindings of one schema by joining its positive preconditions."""

    action: m.Action
    allowed: list[frozenset[str]]
    atoms: list[tuple[str, tuple[tuple[bool, int | str], ...]]]
    dynamic_predicates: frozenset[str]


class _Facts:
    """Atoms reached so far, by predicate, with lazily built indexes on bound positions."""

    def __init__(self) -> None:
        # insertion-ordered (a dict, not a set of strings) so that grounding does not depend on PYTHONHASHSEED
        self.by_predicate: dict[str, dict[tuple[str, ...], None]] = {}
        self.indexes: dict[tuple[str, tuple[int, ...]], dict[tuple[str, ...], list[tuple[str, ...]]]] = {}

    def add(self, predicate: str, args: tuple[str, ...]) -> bool:
        bucket = self.by_predicate.setdefault(predicate, {})
        if args in bucket:
            return False
        bucket[args] = None
        return True

    def invalidate(self, predicates: set[str]) -> None:
        for key in [k for k in self.indexes if k[0] in predicates]:
            del self.indexes[key]

    def lookup(
        self, predicate: str, positions: tuple[int, ...], key: tuple[str, ...]
    ) -> list[tuple[str, ...]]:
        index = self.indexes.get((predicate, positions))
        if index is None:
            index = {}
            for args in self.by_predicate.get(predicate, ()):
                index.setdefault(tuple(args[p] for p in positions), []).append(args)
            self.indexes[(predicate, positions)] = index
        return index.get(key, [])


def _objects_of_type(domain: m.Domain, objects: dict[str, str]) -> dict[str, frozenset[str]]:
    out: dict[str, set[str]] = {"object": set(objects)}
    for name, _ in domain.types:
        out.setdefault(name, set())
    for obj, typ in objects.items():
        for t in list(out):
            if domain.is_subtype(typ, t):
                out[t].add(obj)
    return {t: frozenset(v) for t, v in out.items()}


def _join_plan(action: m.Action, ctx: _Context) -> _Join:
    allowed = [
        frozenset().union(*(ctx.objects_of_type.get(t, frozenset()) for t in p.types))
        for p in action.parameters
    ]
    index = {p.name: i for i, p in enumerate(action.parameters)}
    static_atoms: list[tuple[str, tuple[tuple[bool, int | str], ...]]] = []
    dynamic_atoms: list[tuple[str, tuple[tuple[bool, int | str], ...]]] = []
    for lit in action.preconditions:
        if isinstance(lit, m.Literal) and lit.positive:
            spec = tuple((True, index[t.name]) if t.is_variable else (False, t.name) for t in lit.atom.args)
            static = lit.atom.predicate in ctx.static_predicates
            (static_atoms if static else dynamic_atoms).append((lit.atom.predicate, spec))
    return _Join(action, allowed, static_atoms + dynamic_atoms, frozenset(p for p, _ in dynamic_atoms))


def _bindings(join: _Join, facts: _Facts) -> Iterator[tuple[str, ...]]:
    binding: list[str | None] = [None] * len(join.allowed)
    atoms = join.atoms

    def rec(k: int) -> Iterator[tuple[str, ...]]:
        if k == len(atoms):
            unbound = [i for i, v in enumerate(binding) if v is None]
            if not unbound:
                yield tuple(binding)  # type: ignore[arg-type]
                return
            for combo in product(*(sorted(join.allowed[i]) for i in unbound)):
                full = list(binding)
                for i, o in zip(unbound, combo, strict=True):
                    full[i] = o
                yield tuple(full)  # type: ignore[arg-type]
            return
        predicate, spec = atoms[k]
        positions: list[int] = []
        key: list[str] = []
        for j, (is_var, ref) in enumerate(spec):
            value = binding[ref] if is_var else ref  # type: ignore[index]
            if value is not None:
                positions.append(j)
                key.append(value)  # type: ignore[arg-type]
        for args in facts.lookup(predicate, tuple(positions), tuple(key)):
            newly: list[int] = []
            ok = True
            for j, (is_var, ref) in enumerate(spec):
                if not is_var:
                    continue
                assert isinstance(ref, int)
                current = binding[ref]
                if current is None:
                    if args[j] not in join.allowed[ref]:
                        ok = False
                        break
                    binding[ref] = args[j]
                    newly.append(ref)
                elif current != args[j]:
                    ok = False
                    break
            if ok:
                yield from rec(k + 1)
            for ref in newly:
                binding[ref] = None

    yield from rec(0)


def _context(domain: m.Domain, problem: m.Problem) -> _Context:
    objects = {**dict(domain.constants), **dict(problem.objects)}
    static_predicates = domain.static_predicates()
    static_functions = domain.static_functions()
    static_true = {atom_text(a) for a in problem.init_atoms if a.predicate in static_predicates}
    static_values: dict[str, float] = {}
    init_values: dict[str, float] = {}
    for f, v in problem.init_values:
        (static_values if f.function in static_functions else init_values)[fluent_text(f)] = v
    return _Context(
        domain,
        problem,
        static_predicates,
        static_functions,
        _objects_of_type(domain, objects),
        static_true,
        static_values,
        init_values,
    )


def ground(
    domain: m.Domain,
    problem: m.Problem,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    deadline: Deadline | None = None,
) -> Task:
    """Ground ``problem`` into a task with the reachable ground actions only.

    With a ``deadline``, raises :class:`~flexrr.deadline.OutOfTime` once it has passed.
    """
    clock = deadline if deadline is not None else Deadline.none()
    ctx = _context(domain, problem)
    ctx.tolerance = tolerance
    facts = _Facts()
    for a in problem.init_atoms:
        facts.add(a.predicate, tuple(t.name for t in a.args))
        if a.predicate not in ctx.static_predicates:
            ctx.atom_id(atom_text(a))
    for name in ctx.init_values:
        ctx.fluent_id(name)
    joins = [_join_plan(a, ctx) for a in domain.actions]
    actions: dict[str, GroundAction] = {}
    seen: set[tuple[str, tuple[str, ...]]] = set()
    changed: set[str] | None = None  # None: first round, every schema runs
    while True:
        new_atoms: list[tuple[str, tuple[str, ...]]] = []
        for join in joins:
            if changed is not None and not (join.dynamic_predicates & changed):
                continue
            for args in _bindings(join, facts):
                key = (join.action.name, args)
                if key in seen:
                    continue
                seen.add(key)
                if (len(seen) & 15) == 0:
                    clock.check()
                ga = _ground_action(ctx, join.action, args, tolerance)
                if ga is None:
                    continue
                actions[ga.name] = ga
                binding = {p.name: v for p, v in zip(join.action.parameters, args, strict=True)}
                for atom in join.action.add:
                    new_atoms.append((atom.predicate, ctx.bind(atom.args, binding)))
                for ce in join.action.conditional:  # relaxed: as if every condition could hold
                    for b in ctx.instances(ce.parameters, binding) if ce.add else ():
                        new_atoms.extend((atom.predicate, ctx.bind(atom.args, b)) for atom in ce.add)
        clock.check()
        fresh = {pred for pred, args in new_atoms if facts.add(pred, args)}
        if not fresh:
            break
        facts.invalidate(fresh)
        changed = fresh

    goal = _goal(ctx, problem, tolerance)
    atoms = tuple(sorted(ctx.atom_ids, key=ctx.atom_ids.__getitem__))
    fluents = tuple(sorted(ctx.fluent_ids, key=ctx.fluent_ids.__getitem__))
    init = State(
        frozenset(
            ctx.atom_ids[atom_text(a)] for a in problem.init_atoms if a.predicate not in ctx.static_predicates
        ),
        tuple(ctx.init_values.get(f, math.nan) for f in fluents),
    )
    return Task(
        domain,
        problem,
        atoms,
        fluents,
        frozenset(ctx.static_true),
        dict(ctx.static_values),
        tuple(actions.values()),
        init,
        goal,
        tolerance,
    )


def _ground_action(ctx: _Context, action: m.Action, args: tuple[str, ...], tol: float) -> GroundAction | None:
    try:
        return ctx.action(action, args, strict=True, tol=tol)
    except TooLarge:
        raise InputError(
            ctx.domain.path,
            action.pos.line,
            action.pos.column,
            f"the precondition or a conditional effect of ({action.name} {' '.join(args)}) has more than "
            f"{MAX_ALTERNATIVES} alternatives in disjunctive normal form (too large to compile)",
        ) from None


def _goal(ctx: _Context, problem: m.Problem, tol: float) -> Goal:
    pos: set[int] = set()
    neg: set[int] = set()
    numeric: list[x.NumCondition] = []
    blocked: list[str] = []
    try:
        compound = ctx.formulas(problem.goal_formulas, {}, blocked)
    except TooLarge:
        raise InputError(
            problem.path,
            *section_position(problem.path, "goal"),
            f"a disjunction of the goal has more than {MAX_ALTERNATIVES} alternatives in disjunctive normal form "
            "(too large to compile)",
        ) from None
    clauses: list[Clause] = []
    if compound is not None:
        (more_pos, more_neg, more_num), clauses = compound
        pos |= more_pos
        neg |= more_neg
        numeric.extend(more_num)
    for c in problem.goal:
        if isinstance(c, m.Comparison):
            try:
                numeric.append(ctx.condition(c, {}))
            except _Undefined as exc:
                blocked.append(f"{condition_text(c)} reads {exc.fluent}, which is undefined")
            except ZeroDivisionError:
                blocked.append(f"{condition_text(c)} divides by zero")
        elif isinstance(c, m.Equality) or c.atom.predicate in ctx.static_predicates:
            if not ctx.literal_holds_static(c, {}):
                blocked.append(condition_text(c))
        else:
            aid = ctx.atom_id(atom_text(c.atom))
            assert aid is not None
            (pos if c.positive else neg).add(aid)
    return Goal(frozenset(pos), frozenset(neg), tuple(numeric), tuple(blocked), tuple(clauses))


def ground_step(task: Task, schema: m.Action, args: tuple[str, ...]) -> GroundAction:
    """Ground one action against a finished task, keeping every modality and the reasons it cannot run."""
    ctx = _context(task.domain, task.problem)
    ctx.atom_ids = dict(task.atom_ids)
    ctx.fluent_ids = dict(task.fluent_ids)
    ctx.create = False
    ga = ctx.action(schema, args, strict=False, tol=task.tolerance)
    assert ga is not None  # non-strict grounding keeps every modality
    return ga


def compile_expression(task: Task, expression: m.Expr) -> x.NumExpr:
    """Compile a ground expression over ``task``'s fluents (static ones become numbers).

    Raises ValueError when it reads a fluent that is undefined or unknown to the task.
    """
    ctx = _context(task.domain, task.problem)
    ctx.fluent_ids = dict(task.fluent_ids)
    ctx.create = False
    try:
        return ctx.compile(expression, {})
    except _Undefined as exc:
        raise ValueError(f"{exc.fluent} is undefined in this task") from None
    except ZeroDivisionError:
        raise ValueError("the expression divides by zero") from None
