"""Model to text: the canonical MMA syntax and plain PDDL 2.1.

Both writers are deterministic, so that a flattened or compacted domain can be
compared with another as text (the round-trip tests do exactly that).
Numbers are written in their shortest exact form (``repr``), so reading a
written file gives back the same floats.
"""

from __future__ import annotations

from collections.abc import Mapping

from flexrr.lang import model as m


def number_text(value: float) -> str:
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def term_text(term: m.Term, binding: Mapping[str, str] | None = None) -> str:
    if binding is not None and term.is_variable:
        return binding.get(term.name, term.name)
    return term.name


def fluent_text(f: m.FluentTerm, binding: Mapping[str, str] | None = None) -> str:
    if not f.args:
        return f"({f.function})"
    return f"({f.function} {' '.join(term_text(a, binding) for a in f.args)})"


def atom_text(a: m.Atom, binding: Mapping[str, str] | None = None) -> str:
    if not a.args:
        return f"({a.predicate})"
    return f"({a.predicate} {' '.join(term_text(t, binding) for t in a.args)})"


def expr_text(e: m.Expr, binding: Mapping[str, str] | None = None) -> str:
    if isinstance(e, m.Number):
        return number_text(e.value)
    if isinstance(e, m.FluentTerm):
        return fluent_text(e, binding)
    return f"({e.op} {' '.join(expr_text(a, binding) for a in e.args)})"


def condition_text(c: m.Condition, binding: Mapping[str, str] | None = None) -> str:
    if isinstance(c, m.Literal):
        text = atom_text(c.atom, binding)
        return text if c.positive else f"(not {text})"
    if isinstance(c, m.Equality):
        text = f"(= {term_text(c.left, binding)} {term_text(c.right, binding)})"
        return text if c.positive else f"(not {text})"
    return f"({c.op} {expr_text(c.lhs, binding)} {expr_text(c.rhs, binding)})"


def formula_text(f: m.Formula, binding: Mapping[str, str] | None = None) -> str:
    """A formula in negation normal form, as PDDL."""
    if isinstance(f, (m.And, m.Or)):
        word = "and" if isinstance(f, m.And) else "or"
        return f"({word} {' '.join(formula_text(i, binding) for i in f.items)})"
    if isinstance(f, m.Quantified):
        word = "forall" if f.universal else "exists"
        return f"({word} ({_params(f.parameters)}) {formula_text(f.body, binding)})"
    return condition_text(f, binding)


def conditional_text(c: m.ConditionalEffect, binding: Mapping[str, str] | None = None) -> str:
    """A conditional effect as PDDL: ``(forall (vars) (when condition (and effects)))``."""
    effects = [
        *(atom_text(a, binding) for a in c.add),
        *(f"(not {atom_text(a, binding)})" for a in c.delete),
        *(effect_text(e, binding) for e in c.num_effects),
    ]
    text = effects[0] if len(effects) == 1 else f"(and {' '.join(effects)})"
    if c.condition:
        cond = c.condition[0] if len(c.condition) == 1 else m.And(c.condition)
        text = f"(when {formula_text(cond, binding)} {text})"
    if c.parameters and not (binding is not None and all(p.name in binding for p in c.parameters)):
        text = f"(forall ({_params(c.parameters)}) {text})"
    return text


def effect_text(e: m.NumericEffect, binding: Mapping[str, str] | None = None) -> str:
    return f"({e.op} {fluent_text(e.fluent, binding)} {expr_text(e.expr, binding)})"


def _conjunction(items: list[str], indent: str) -> str:
    if not items:
        return "()"
    if len(items) == 1:
        return items[0]
    sep = "\n" + indent + "     "
    return "(and " + sep.join(items) + ")"


def _typed(pairs: list[tuple[str, str]]) -> str:
    """Write ``a b - t1 c - t2`` grouping consecutive names of the same type."""
    out: list[str] = []
    i = 0
    while i < len(pairs):
        j = i
        while j < len(pairs) and pairs[j][1] == pairs[i][1]:
            j += 1
        out.append(" ".join(n for n, _ in pairs[i:j]) + f" - {pairs[i][1]}")
        i = j
    return " ".join(out)


def _param_type(p: m.Parameter) -> str:
    return p.types[0] if len(p.types) == 1 else f"(either {' '.join(p.types)})"


def _params(params: tuple[m.Parameter, ...]) -> str:
    return _typed([(p.name, _param_type(p)) for p in params])


def _signature(sig: m.Signature) -> str:
    if not sig.parameters:
        return f"({sig.name})"
    return f"({sig.name} {_params(sig.parameters)})"


def _action_pre(a: m.Action) -> list[str]:
    return [
        *(condition_text(c) for c in (*a.preconditions, *a.num_preconditions)),
        *(formula_text(f) for f in a.formulas),
    ]


def _action_eff(a: m.Action) -> list[str]:
    return [
        *(atom_text(x) for x in a.add),
        *(f"(not {atom_text(x)})" for x in a.delete),
        *(effect_text(e) for e in a.num_effects),
        *(conditional_text(c) for c in a.conditional),
    ]


def _over_all(a: m.Action) -> str:
    return f"\n  :condition (over all {_conjunction([condition_text(c) for c in a.over_all], '  ')})"


def _mma_action(a: m.Action) -> str:
    lines = [f"(:action {a.name}", f"  :parameters ({_params(a.parameters)})"]
    lines.append(f"  :precondition {_conjunction(_action_pre(a), '  ')}")
    lines.append(f"  :effect {_conjunction(_action_eff(a), '  ')}")
    text = "\n".join(lines)
    if a.over_all:
        text += _over_all(a)
    if not (
        a.is_plain
        and a.modalities[0].name == m.DEFAULT_MODALITY
        and not a.modalities[0].preconditions
        and not a.modalities[0].effects
    ):
        mods = []
        for mod in a.modalities:
            pre = _conjunction([condition_text(c) for c in mod.preconditions], "        ")
            eff = _conjunction([effect_text(e) for e in mod.effects], "        ")
            mods.append(f"({mod.name}\n     :precondition {pre}\n     :effect {eff})")
        text += "\n  :modalities\n    (" + "\n     ".join(mods) + ")"
    return text + ")"


def _header(d: m.Domain, requirements: tuple[str, ...]) -> list[str]:
    out = [f"(define (domain {d.name})"]
    if requirements:
        out.append(f"(:requirements {' '.join(requirements)})")
    if d.types:
        out.append(f"(:types {_typed(list(d.types))})")
    if d.constants:
        out.append(f"(:constants {_typed(list(d.constants))})")
    if d.predicates:
        out.append("(:predicates " + "\n             ".join(_signature(p) for p in d.predicates) + ")")
    if d.functions:
        out.append("(:functions " + "\n            ".join(_signature(f) for f in d.functions) + ")")
    return out


def write_mma_domain(d: m.Domain) -> str:
    """Write ``d`` in the canonical MMA syntax (``:modalities ((name :precondition ... :effect ...))``)."""
    parts = _header(d, d.requirements)
    parts.extend(_mma_action(a) for a in d.actions)
    return "\n".join(parts) + "\n)\n"


def write_pddl_domain(d: m.Domain) -> str:
    """Write a domain whose actions all have one modality as plain PDDL 2.1.

    The single modality's numeric parts are merged into the action's
    precondition and effect; ``over all`` conditions are kept as a comment,
    since PDDL 2.1 level 2 has no place for them.
    """
    parts = _header(d, tuple(r for r in d.requirements if r not in (":multi-modality", ":modalities")))
    for a in d.actions:
        if not a.is_plain:
            raise ValueError(f"action {a.name} has {len(a.modalities)} modalities: flatten the domain first")
        mod = a.modalities[0]
        pre = [*_action_pre(a), *(condition_text(c) for c in mod.preconditions)]
        eff = [*_action_eff(a), *(effect_text(e) for e in mod.effects)]
        text = (
            f"(:action {a.name}\n  :parameters ({_params(a.parameters)})\n"
            f"  :precondition {_conjunction(pre, '  ')}\n  :effect {_conjunction(eff, '  ')})"
        )
        if a.over_all:
            over = " ".join(condition_text(c) for c in a.over_all)
            text = f"; over all: {over}\n" + text
        parts.append(text)
    return "\n".join(parts) + "\n)\n"


def write_problem(p: m.Problem) -> str:
    """Write a problem in PDDL 2.1 syntax."""
    lines = [f"(define (problem {p.name})", f"(:domain {p.domain_name})"]
    if p.objects:
        lines.append(f"(:objects {_typed(list(p.objects))})")
    init = [atom_text(a) for a in p.init_atoms]
    init += [f"(= {fluent_text(f)} {number_text(v)})" for f, v in p.init_values]
    lines.append("(:init " + "\n       ".join(init) + ")")
    goal = [*(condition_text(c) for c in p.goal), *(formula_text(f) for f in p.goal_formulas)]
    lines.append(f"(:goal {_conjunction(goal, '')})")
    if p.metric is not None:
        lines.append(f"(:metric {p.metric.direction} {expr_text(p.metric.expr)})")
    return "\n".join(lines) + "\n)\n"
