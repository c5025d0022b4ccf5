"""Syntax tree to typed model: resolve names, types and arities, sort out modalities.

The checker is where MMA-PDDL's rules live: a modality holds only numeric
conditions and effects (Def. 3); numeric parts written in the action's own
``:precondition``/``:effect`` are common to every modality; a common and a
modality effect may not both change the same fluent. Every violation becomes
an :class:`~flexrr.errors.InputError` at the offending node.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TypeVar

from flexrr.errors import InputError
from flexrr.lang import model as m
from flexrr.lang import syntax as s
from flexrr.lang.accumulators import undefined_accumulators

KNOWN_REQUIREMENTS = frozenset(
    [
        ":strips",
        ":typing",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":equality",
        ":existential-preconditions",
        ":universal-preconditions",
        ":quantified-preconditions",
        ":conditional-effects",
        ":fluents",
        ":numeric-fluents",
        ":object-fluents",
        ":adl",
        ":durative-actions",
        ":duration-inequalities",
        ":continuous-effects",
        ":derived-predicates",
        ":timed-initial-literals",
        ":preferences",
        ":constraints",
        ":action-costs",
        ":multi-modality",
        ":modalities",
    ]
)

# ``total-time`` may be used in a metric without being declared (IPC convention).
TOTAL_TIME = "total-time"


@dataclass
class _Scope:
    """What names mean while one action, goal or init is being checked."""

    variables: dict[str, tuple[str, ...]]
    objects: dict[str, str]
    modalities: dict[str, s.Pos] = field(default_factory=dict)


@dataclass
class _Parts:
    """A condition or effect split into its propositional, common and per-modality parts."""

    literals: list[m.Literal | m.Equality] = field(default_factory=list)
    comparisons: list[m.Comparison] = field(default_factory=list)
    add: list[m.Atom] = field(default_factory=list)
    delete: list[m.Atom] = field(default_factory=list)
    effects: list[tuple[m.NumericEffect, s.Pos]] = field(default_factory=list)
    modal_pre: dict[str, list[m.Comparison]] = field(default_factory=dict)
    modal_eff: dict[str, list[tuple[m.NumericEffect, s.Pos]]] = field(default_factory=dict)
    formulas: list[m.Formula] = field(default_factory=list)
    conditional: list[m.ConditionalEffect] = field(default_factory=list)


class _Checker:
    def __init__(self, path: str) -> None:
        self.path = path
        self.types: dict[str, str] = {"object": ""}
        self.predicates: dict[str, m.Signature] = {}
        self.functions: dict[str, m.Signature] = {}
        self.constants: dict[str, str] = {}
        self.warnings: list[str] = []

    def warn(self, pos: s.Pos, message: str) -> None:
        self.warnings.append(f"{self.path}:{pos.line}:{pos.column}: warning: {message}")

    def error(self, pos: s.Pos, message: str) -> InputError:
        return InputError(self.path, pos.line, pos.column, message)

    # ------------------------------------------------------------ types
    def is_subtype(self, child: str, ancestor: str) -> bool:
        seen: set[str] = set()
        current = child
        while current and current not in seen:
            if current == ancestor:
                return True
            seen.add(current)
            current = self.types.get(current, "")
        return ancestor == "object"

    def check_type(self, name: str, pos: s.Pos) -> None:
        if name not in self.types:
            raise self.error(pos, f"unknown type '{name}'")

    def compatible(self, have: tuple[str, ...], want: tuple[str, ...], exact: bool) -> bool:
        for h in have:
            for w in want:
                if self.is_subtype(h, w) or (not exact and self.is_subtype(w, h)):
                    return True
        return False

    # ------------------------------------------------------------ domain
    def requirements(self, reqs: tuple[tuple[str, s.Pos], ...]) -> tuple[str, ...]:
        for name, pos in reqs:
            if name not in KNOWN_REQUIREMENTS:
                raise self.error(pos, f"unknown requirement '{name}'")
        return tuple(name for name, _ in reqs)

    def declare_types(self, typed: tuple[s.STyped, ...]) -> tuple[tuple[str, str], ...]:
        declared: list[tuple[str, str]] = []
        for t in typed:
            if t.name in ("object", "number"):
                if t.name == "number":
                    raise self.error(t.pos, "'number' is reserved and cannot be declared as a type")
                continue
            parent = t.types[0] if t.types else "object"
            if len(t.types) > 1:
                raise self.error(t.pos, f"type '{t.name}' cannot have an 'either' supertype")
            if t.name in self.types and t.name != "object" and any(n == t.name for n, _ in declared):
                raise self.error(t.pos, f"type '{t.name}' is declared twice")
            self.types[t.name] = parent
            declared.append((t.name, parent))
        for _, parent in declared:
            if parent not in self.types:
                self.types[parent] = "object"
        for name, _ in declared:  # no cycles
            seen: set[str] = set()
            current = name
            while current:
                if current in seen:
                    pos = next(t.pos for t in typed if t.name == name)
                    raise self.error(pos, f"type '{name}' is its own ancestor")
                seen.add(current)
                current = self.types.get(current, "")
        return tuple(declared)

    def declare_objects(
        self, typed: tuple[s.STyped, ...], into: dict[str, str], what: str
    ) -> list[tuple[str, str]]:
        out: list[tuple[str, str]] = []
        for obj in typed:
            if obj.name.startswith("?"):
                raise self.error(obj.pos, f"{what} name '{obj.name}' cannot be a variable")
            if len(obj.types) > 1:
                raise self.error(obj.pos, f"{what} '{obj.name}' cannot have an 'either' type")
            type_name = obj.types[0] if obj.types else "object"
            self.check_type(type_name, obj.pos)
            if obj.name in into and into[obj.name] != type_name:
                raise self.error(obj.pos, f"{what} '{obj.name}' is declared twice with different types")
            if obj.name in into:
                continue
            into[obj.name] = type_name
            out.append((obj.name, type_name))
        return out

    def parameters(self, typed: tuple[s.STyped, ...], what: str) -> tuple[m.Parameter, ...]:
        seen: set[str] = set()
        params: list[m.Parameter] = []
        for p in typed:
            if not p.name.startswith("?"):
                raise self.error(p.pos, f"parameter '{p.name}' of {what} must be a ?variable")
            if p.name in seen:
                raise self.error(p.pos, f"parameter '{p.name}' of {what} is declared twice")
            seen.add(p.name)
            types = p.types or ("object",)
            for t in types:
                self.check_type(t, p.pos)
            params.append(m.Parameter(p.name, types))
        return tuple(params)

    def signatures(self, skeletons: tuple[s.SSkeleton, ...], into: dict[str, m.Signature], what: str) -> None:
        for sk in skeletons:
            if sk.name in into:
                raise self.error(sk.pos, f"{what} '{sk.name}' is declared twice")
            if what == "function" and sk.name in self.predicates:
                self.warn(
                    sk.pos,
                    f"function '{sk.name}' has the name of a predicate; they are kept apart "
                    "(predicates and functions are separate namespaces)",
                )
            into[sk.name] = m.Signature(sk.name, self.parameters(sk.params, f"{what} '{sk.name}'"))

    def domain(self, node: s.SDomain) -> m.Domain:
        requirements = self.requirements(node.requirements)
        types = self.declare_types(node.types)
        constants = self.declare_objects(node.constants, self.constants, "constant")
        self.signatures(node.predicates, self.predicates, "predicate")
        self.signatures(node.functions, self.functions, "function")
        actions: list[m.Action] = []
        for sa in node.actions:
            if any(a.name == sa.name for a in actions):
                raise self.error(sa.pos, f"action '{sa.name}' is declared twice")
            actions.append(self.action(sa))
        return m.Domain(
            name=node.name,
            requirements=requirements,
            types=types,
            constants=tuple(constants),
            predicates=tuple(self.predicates.values()),
            functions=tuple(self.functions.values()),
            actions=tuple(actions),
            path=self.path,
            warnings=tuple(self.warnings),
        )

    # ------------------------------------------------------------ terms and expressions
    def term(self, t: s.STerm, scope: _Scope) -> tuple[m.Term, tuple[str, ...], bool]:
        """Resolve a term; return it, its type(s), and whether the type is exact (an object)."""
        if t.is_variable:
            if t.text not in scope.variables:
                raise self.error(t.pos, f"unknown variable '{t.text}'")
            return m.Term(t.text), scope.variables[t.text], False
        if t.text in scope.objects:
            return m.Term(t.text), (scope.objects[t.text],), True
        raise self.error(t.pos, f"unknown object '{t.text}'")

    def arguments(
        self, name: str, sig: m.Signature, args: tuple[s.STerm, ...], pos: s.Pos, scope: _Scope, what: str
    ) -> tuple[m.Term, ...]:
        if len(args) != sig.arity:
            raise self.error(pos, f"{what} '{name}' takes {sig.arity} argument(s), got {len(args)}")
        out: list[m.Term] = []
        for arg, param in zip(args, sig.parameters, strict=True):
            term, have, exact = self.term(arg, scope)
            if not self.compatible(have, param.types, exact):
                raise self.error(
                    arg.pos,
                    f"argument '{arg.text}' of {what} '{name}' has type {'/'.join(have)}, "
                    f"expected {' or '.join(param.types)}",
                )
            out.append(term)
        return tuple(out)

    def atom(self, a: s.SAtom, scope: _Scope) -> m.Atom:
        sig = self.predicates.get(a.predicate)
        if sig is None:
            hint = " (it is a function)" if a.predicate in self.functions else ""
            raise self.error(a.pos, f"unknown predicate '{a.predicate}'{hint}")
        return m.Atom(a.predicate, self.arguments(a.predicate, sig, a.args, a.pos, scope, "predicate"))

    def fluent(self, f: s.SFluent, scope: _Scope, allow_total_time: bool = False) -> m.FluentTerm:
        sig = self.functions.get(f.name)
        if sig is None:
            if allow_total_time and f.name == TOTAL_TIME and not f.args:
                return m.FluentTerm(TOTAL_TIME, ())
            hint = " (it is a predicate)" if f.name in self.predicates else ""
            raise self.error(f.pos, f"unknown function '{f.name}'{hint}")
        return m.FluentTerm(f.name, self.arguments(f.name, sig, f.args, f.pos, scope, "function"))

    def expr(self, e: s.SExpr, scope: _Scope, allow_total_time: bool = False) -> m.Expr:
        if isinstance(e, s.SNumber):
            return m.Number(e.value)
        if isinstance(e, s.SFluent):
            return self.fluent(e, scope, allow_total_time)
        if isinstance(e, s.SVarExpr):
            raise self.error(e.pos, f"'{e.term.text}' is an object variable, not a number")
        args = tuple(self.expr(a, scope, allow_total_time) for a in e.args)
        if e.op == "/" and len(args) != 2:
            raise self.error(e.pos, f"'/' takes 2 arguments, got {len(args)}")
        if e.op == "-" and len(args) > 2:
            raise self.error(e.pos, f"'-' takes 1 or 2 arguments, got {len(args)}")
        return m.Op(e.op, args)

    # ------------------------------------------------------------ conditions
    def _as_object_term(self, e: s.SExpr, scope: _Scope) -> s.STerm | None:
        if isinstance(e, s.SVarExpr):
            return e.term
        if isinstance(e, s.SFluent) and e.bare and e.name not in self.functions and e.name in scope.objects:
            return s.STerm(e.name, e.pos)
        return None

    def condition(
        self,
        c: s.SCond,
        scope: _Scope,
        parts: _Parts,
        positive: bool = True,
        modality: str | None = None,
        allow_modalities: bool = False,
    ) -> None:
        """Split a condition into literals, comparisons and (in negation normal form) compound formulas."""
        if isinstance(c, s.SAnd) and (positive or len(c.items) == 1):
            for item in c.items:
                self.condition(item, scope, parts, positive, modality, allow_modalities)
        elif isinstance(c, s.SNot):
            self.condition(c.item, scope, parts, not positive, modality, allow_modalities)
        elif isinstance(c, s.SOr) and (not positive or len(c.items) == 1):
            for item in c.items:  # (not (or a b)) is (and (not a) (not b))
                self.condition(item, scope, parts, positive, modality, allow_modalities)
        elif isinstance(c, s.SImply) and not positive:
            self.condition(c.left, scope, parts, True, modality, allow_modalities)
            self.condition(c.right, scope, parts, False, modality, allow_modalities)
        elif isinstance(c, s.SModalityCond):
            self.modality_label(c.modality, c.pos, scope, allow_modalities, modality, positive)
            parts.modal_pre.setdefault(c.modality, [])
            for item in c.items:
                self.condition(item, scope, parts, True, c.modality, allow_modalities)
        elif isinstance(c, (s.SAtom, s.SCompare)):
            self.leaf_condition(c, scope, parts, positive, modality)
        else:
            self.compound(c, scope, parts, positive, modality)

    def leaf_condition(
        self, c: s.SAtom | s.SCompare, scope: _Scope, parts: _Parts, positive: bool, modality: str | None
    ) -> None:
        leaf = self.formula(c, scope, positive)
        if isinstance(leaf, m.Comparison):
            if modality is None:
                parts.comparisons.append(leaf)
            else:
                parts.modal_pre.setdefault(modality, []).append(leaf)
            return
        if not isinstance(leaf, (m.Literal, m.Equality)):  # a negated numeric '=' is a disjunction
            self.compound(c, scope, parts, positive, modality)
            return
        if modality is not None:
            what = f"({c.predicate} ...)" if isinstance(c, s.SAtom) else "(an equality)"
            raise self.error(
                c.pos,
                f"modality '{modality}' has propositional content {what}: the propositional "
                "part is shared by every modality (Def. 3)",
            )
        parts.literals.append(leaf)

    def compound(
        self, c: s.SCond, scope: _Scope, parts: _Parts, positive: bool, modality: str | None
    ) -> None:
        """A disjunction or quantifier (after pushing negation in): kept as a formula for grounding."""
        if modality is not None:
            raise self.error(
                c.pos,
                f"modality '{modality}' has a disjunctive or quantified condition: a modality "
                "holds a conjunction of numeric conditions (Def. 3)",
            )
        parts.formulas.append(self.formula(c, scope, positive))

    def formula(self, c: s.SCond, scope: _Scope, positive: bool = True) -> m.Formula:
        """``c`` (negated unless ``positive``) in negation normal form."""
        if isinstance(c, s.SNot):
            return self.formula(c.item, scope, not positive)
        if isinstance(c, (s.SAnd, s.SOr)):
            items = tuple(self.formula(i, scope, positive) for i in c.items)
            return m.junction(isinstance(c, s.SAnd) == positive, items)
        if isinstance(c, s.SImply):  # a → b is ¬a ∨ b
            parts = (self.formula(c.left, scope, not positive), self.formula(c.right, scope, positive))
            return m.junction(not positive, parts)
        if isinstance(c, s.SQuantified):
            params, inner = self.bound_scope(c.params, scope, "forall" if c.universal else "exists")
            body = self.formula(c.body, inner, positive)
            return m.Quantified(c.universal == positive, params, body) if params else body
        if isinstance(c, s.SAtom):
            return m.Literal(self.atom(c, scope), positive)
        if isinstance(c, s.SCompare):
            return self.comparison(c, scope, positive)
        raise self.error(c.pos, f"modality block '{c.modality}:' inside a compound condition")

    def comparison(self, c: s.SCompare, scope: _Scope, positive: bool) -> m.Formula:
        left, right = self._as_object_term(c.lhs, scope), self._as_object_term(c.rhs, scope)
        if c.op == "=" and left is not None and right is not None:
            lt, _, _ = self.term(left, scope)
            rt, _, _ = self.term(right, scope)
            return m.Equality(lt, rt, positive)
        lhs, rhs = self.expr(c.lhs, scope), self.expr(c.rhs, scope)
        if positive:
            return m.Comparison(c.op, lhs, rhs)
        if c.op == "=":  # x ≠ y: x < y or x > y
            return m.Or((m.Comparison("<", lhs, rhs), m.Comparison(">", lhs, rhs)))
        return m.Comparison(m.NEGATED_COMPARISON[c.op], lhs, rhs)

    def bound_scope(
        self, typed: tuple[s.STyped, ...], scope: _Scope, what: str
    ) -> tuple[tuple[m.Parameter, ...], _Scope]:
        """The variables of a ``forall``/``exists`` and the scope inside it."""
        params = self.parameters(typed, what)
        for p, t in zip(params, typed, strict=True):
            if p.name in scope.variables:
                raise self.error(t.pos, f"variable '{p.name}' of {what} is already bound outside it")
        variables = {**scope.variables, **{p.name: p.types for p in params}}
        return params, _Scope(variables, scope.objects, scope.modalities)

    def modality_label(
        self, label: str, pos: s.Pos, scope: _Scope, allowed: bool, outer: str | None, positive: bool = True
    ) -> None:
        if not allowed:
            raise self.error(
                pos,
                f"modality block '{label}:' is only allowed in an action that declares "
                ":modalities (name, ...)",
            )
        if outer is not None:
            raise self.error(pos, f"modality block '{label}:' inside modality block '{outer}:'")
        if not positive:
            raise self.error(pos, f"modality block '{label}:' cannot be negated")
        if label not in scope.modalities:
            declared = ", ".join(scope.modalities) or "none"
            raise self.error(pos, f"unknown modality '{label}' (declared: {declared})")

    # ------------------------------------------------------------ effects
    def effect(
        self,
        e: s.SEff,
        scope: _Scope,
        parts: _Parts,
        modality: str | None = None,
        allow_modalities: bool = False,
    ) -> None:
        if isinstance(e, s.SAndEff):
            for item in e.items:
                self.effect(item, scope, parts, modality, allow_modalities)
        elif isinstance(e, (s.SAdd, s.SDel)):
            if modality is not None:
                raise self.error(
                    e.pos,
                    f"modality '{modality}' has a propositional effect "
                    f"({e.atom.predicate} ...): the propositional part is shared by every "
                    "modality (Def. 3)",
                )
            (parts.add if isinstance(e, s.SAdd) else parts.delete).append(self.atom(e.atom, scope))
        elif isinstance(e, s.SNumEff):
            effect = m.NumericEffect(e.op, self.fluent(e.fluent, scope), self.expr(e.expr, scope))
            if modality is None:
                parts.effects.append((effect, e.pos))
            else:
                parts.modal_eff.setdefault(modality, []).append((effect, e.pos))
        elif isinstance(e, s.SModalityEff):
            self.modality_label(e.modality, e.pos, scope, allow_modalities, modality)
            parts.modal_eff.setdefault(e.modality, [])
            for item in e.items:
                self.effect(item, scope, parts, e.modality, allow_modalities)
        elif isinstance(e, (s.SWhen, s.SForallEff)):
            if modality is not None:
                what = "conditional effect ('when')" if isinstance(e, s.SWhen) else "'forall' effect"
                raise self.error(
                    e.pos,
                    f"a {what} inside modality '{modality}': conditional effects are common to every modality",
                )
            self.conditional(e, scope, (), (), parts.conditional)
        else:  # pragma: no cover
            raise TypeError(e)

    def conditional(
        self,
        e: s.SWhen | s.SForallEff,
        scope: _Scope,
        params: tuple[m.Parameter, ...],
        condition: tuple[m.Formula, ...],
        out: list[m.ConditionalEffect],
    ) -> None:
        """A ``when``/``forall`` effect, nested ones flattened (their variables and conditions accumulate)."""
        if isinstance(e, s.SForallEff):
            new, scope = self.bound_scope(e.params, scope, "forall")
            params = (*params, *new)
        else:
            condition = (*condition, self.formula(e.condition, scope))
        sub = _Parts()
        pending = [e.effect]
        while pending:
            item = pending.pop(0)
            if isinstance(item, s.SAndEff):
                pending[:0] = item.items
            elif isinstance(item, (s.SWhen, s.SForallEff)):
                self.conditional(item, scope, params, condition, out)
            elif isinstance(item, s.SModalityEff):
                raise self.error(item.pos, f"modality block '{item.modality}:' inside a conditional effect")
            else:
                self.effect(item, scope, sub)
        if sub.add or sub.delete or sub.effects:
            effects = tuple(x for x, _ in sub.effects)
            out.append(
                m.ConditionalEffect(params, condition, tuple(sub.add), tuple(sub.delete), effects, e.pos)
            )

    # ------------------------------------------------------------ actions
    def action(self, sa: s.SAction) -> m.Action:
        fields: dict[str, s.SField] = {}
        for f in sa.fields:
            if f.keyword in fields:
                raise self.error(f.pos, f"action '{sa.name}' has a second :{f.keyword}")
            fields[f.keyword] = f
        if "modalities" in fields and "modality-names" in fields:
            raise self.error(fields["modality-names"].pos, f"action '{sa.name}' declares :modalities twice")
        params_field = _field(fields, "parameters", s.SParametersField)
        params = self.parameters(params_field.value if params_field else (), f"action '{sa.name}'")
        scope = _Scope({p.name: p.types for p in params}, {**self.constants})
        names = _field(fields, "modality-names", s.SModalityNamesField)
        inline = names is not None
        if names is not None:
            for name, pos in names.value:
                if name in scope.modalities:
                    raise self.error(pos, f"modality '{name}' is declared twice")
                scope.modalities[name] = pos
        parts = self.action_parts(sa, fields, scope, inline)
        modal_eff_pos: dict[str, list[tuple[m.NumericEffect, s.Pos]]] = {}
        modalities = self.modalities(fields, scope, parts, modal_eff_pos)
        common_targets = {e.fluent for e, _ in parts.effects}
        for name, effs in modal_eff_pos.items():
            for e, pos in effs:
                if e.fluent in common_targets:
                    raise self.error(
                        pos,
                        f"modality '{name}' of action '{sa.name}' changes "
                        f"({e.fluent.function} ...), which a common effect also changes",
                    )
        over_all: list[m.Condition] = []
        condition = _field(fields, "condition", s.SCondsField)
        if condition is not None:
            oparts = _Parts()
            for c in condition.value:
                self.condition(c, scope, oparts)
            if oparts.formulas:
                raise self.error(
                    condition.pos, "an over all condition must be a conjunction of literals and comparisons"
                )
            over_all = [*oparts.literals, *oparts.comparisons]
        return m.Action(
            name=sa.name,
            parameters=params,
            preconditions=tuple(parts.literals),
            num_preconditions=tuple(parts.comparisons),
            add=tuple(parts.add),
            delete=tuple(parts.delete),
            num_effects=tuple(e for e, _ in parts.effects),
            modalities=tuple(modalities),
            over_all=tuple(over_all),
            pos=sa.pos,
            formulas=tuple(parts.formulas),
            conditional=tuple(parts.conditional),
        )

    def action_parts(self, sa: s.SAction, fields: dict[str, s.SField], scope: _Scope, inline: bool) -> _Parts:
        """The action's preconditions and effects: common ones, and those labelled by modality (inline)."""
        parts = _Parts()
        precondition = _field(fields, "precondition", s.SCondField)
        if precondition is not None:
            self.condition(precondition.value, scope, parts, allow_modalities=inline)
        effect = _field(fields, "effect", s.SEffField)
        if effect is not None:
            self.effect(effect.value, scope, parts, allow_modalities=inline)
        pres = _field(fields, "numprecondition", s.SCondsField)
        if pres is not None:
            self.needs_inline(sa, pres, inline)
            for c in pres.value:
                self.condition(c, scope, parts, allow_modalities=True)
        effs = _field(fields, "numeffect", s.SEffsField)
        if effs is not None:
            self.needs_inline(sa, effs, inline)
            for e in effs.value:
                self.effect(e, scope, parts, allow_modalities=True)
        return parts

    def needs_inline(self, sa: s.SAction, f: s.SField, inline: bool) -> None:
        if not inline:
            raise self.error(f.pos, f":{f.keyword} needs :modalities (name, ...) in action '{sa.name}'")

    def modalities(
        self,
        fields: dict[str, s.SField],
        scope: _Scope,
        parts: _Parts,
        modal_eff_pos: dict[str, list[tuple[m.NumericEffect, s.Pos]]],
    ) -> list[m.Modality]:
        """The action's modalities (canonical definitions, inline labels, or the default one)."""
        modalities: list[m.Modality] = []
        defs = _field(fields, "modalities", s.SModalitiesField)
        if defs is not None:
            for d in defs.value:
                if any(x.name == d.name for x in modalities):
                    raise self.error(d.pos, f"modality '{d.name}' is declared twice")
                sub = _Parts()
                if d.precondition is not None:
                    self.condition(d.precondition, scope, sub, modality=d.name)
                if d.effect is not None:
                    self.effect(d.effect, scope, sub, modality=d.name)
                pre = sub.modal_pre.get(d.name, [])
                effs = sub.modal_eff.get(d.name, [])
                modal_eff_pos[d.name] = effs
                modalities.append(m.Modality(d.name, tuple(pre), tuple(e for e, _ in effs)))
        elif "modality-names" in fields:
            for name in scope.modalities:
                effs = parts.modal_eff.get(name, [])
                modal_eff_pos[name] = effs
                modalities.append(
                    m.Modality(name, tuple(parts.modal_pre.get(name, [])), tuple(e for e, _ in effs))
                )
        else:
            modalities.append(m.Modality(m.DEFAULT_MODALITY))
        return modalities

    # ------------------------------------------------------------ problems
    def load_domain_names(self, domain: m.Domain) -> None:
        for name, parent in domain.types:
            self.types[name] = parent
        for name, _ in domain.types:
            self.types.setdefault(self.types[name], "object")
        self.constants = dict(domain.constants)
        self.predicates = {p.name: p for p in domain.predicates}
        self.functions = {f.name: f for f in domain.functions}

    def problem(self, node: s.SProblem, domain: m.Domain) -> m.Problem:
        self.load_domain_names(domain)
        if node.domain_name != domain.name:
            # a warning, as in the planners of the field: IPC-2023 fo-sailing p19 names 'sailing-ln' for
            # 'sailing_ln'; a problem truly for another domain fails on its names below
            self.warn(
                node.domain_pos,
                f"problem is for domain '{node.domain_name}', but the domain is '{domain.name}' (read with it)",
            )
        self.requirements(node.requirements)
        objects: dict[str, str] = dict(self.constants)
        declared = self.declare_objects(node.objects, objects, "object")
        scope = _Scope({}, objects)
        atoms: list[m.Atom] = []
        seen_atoms: set[m.Atom] = set()
        for sa in node.init_atoms:
            atom = self.atom(sa, scope)
            if atom.predicate in ("=",):  # pragma: no cover - grammar keeps '=' apart
                continue
            if atom not in seen_atoms:
                seen_atoms.add(atom)
                atoms.append(atom)
        values: dict[m.FluentTerm, float] = {}
        for sf, number in node.init_values:
            if sf.name not in self.functions:
                self.warn(
                    sf.pos, f"the domain declares no function '{sf.name}': its initial value is ignored"
                )
                continue
            fluent = self.fluent(sf, scope)
            if fluent in values and values[fluent] != number.value:
                raise self.error(
                    sf.pos,
                    f"fluent ({sf.name} {' '.join(a.text for a in sf.args)}) is given two "
                    "different initial values",
                )
            values[fluent] = number.value
        goal: list[m.Condition] = []
        goal_formulas: list[m.Formula] = []
        if node.goal is not None:
            parts = _Parts()
            self.condition(node.goal, scope, parts)
            goal = [*parts.literals, *parts.comparisons]
            goal_formulas = parts.formulas
        metric = None
        if node.metric is not None:
            direction, expr, _ = node.metric
            metric = m.Metric(direction, self.expr(expr, scope, allow_total_time=True))
        problem = m.Problem(
            name=node.name,
            domain_name=node.domain_name,
            objects=tuple(declared),
            init_atoms=tuple(atoms),
            init_values=tuple(values.items()),
            goal=tuple(goal),
            metric=metric,
            path=self.path,
            goal_formulas=tuple(goal_formulas),
        )
        return self.start_accumulators(problem, domain, dict(node.sections).get("init", node.pos))

    def start_accumulators(self, problem: m.Problem, domain: m.Domain, pos: s.Pos) -> m.Problem:
        """The problem with its unread, undefined accumulators at 0 (:mod:`flexrr.lang.accumulators`)."""
        names = undefined_accumulators(domain, problem)
        for name in names:
            self.warn(
                pos,
                f"({name}) is never initialised; no condition, goal or effect reads it, so it starts at 0",
            )
        started = tuple((m.FluentTerm(name, ()), 0.0) for name in names)
        return replace(problem, init_values=problem.init_values + started, warnings=tuple(self.warnings))


def check_domain(node: s.SDomain, path: str) -> m.Domain:
    """Resolve a parsed domain into the typed model."""
    return _Checker(path).domain(node)


def check_problem(node: s.SProblem, domain: m.Domain, path: str) -> m.Problem:
    """Resolve a parsed problem against ``domain``."""
    return _Checker(path).problem(node, domain)


_F = TypeVar("_F", bound=s.SField)


def _field(fields: dict[str, s.SField], keyword: str, kind: type[_F]) -> _F | None:
    """The field ``:keyword`` of an action, if it has one (of the class the parser builds for it)."""
    found = fields.get(keyword)
    if found is None:
        return None
    if not isinstance(found, kind):  # pragma: no cover - the parser builds each keyword's class
        raise TypeError(f":{keyword} is a {type(found).__name__}, not a {kind.__name__}")
    return found
