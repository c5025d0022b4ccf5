"""Flattening and compacting (Fig. 3.2 of the thesis).

*Flattening* writes an MMA domain as plain PDDL 2.1: one action per modality,
whose numeric part is the action's common numeric part followed by the
modality's. *Compacting* goes back: plain actions with the same parameter
types and the same propositional preconditions and effects (up to the names
of their parameters) become one MMA whose modalities are their numeric parts.

Names: the flattened action of modality ``m`` of ``a`` is ``a`` when ``a`` has
one modality or ``m == a``, and ``a_m`` otherwise. Compacting inverts this:
a group ``drive_safe, drive_cruise`` becomes ``drive`` with modalities
``safe, cruise``; a group without such a prefix (IPC ZenoTravel's ``fly`` and
``zoom``) takes the first name, and its modalities keep the action names
(``fly`` with modalities ``fly`` and ``zoom``). So flatten ∘ compact ∘ flatten
= flatten and compact ∘ flatten ∘ compact = compact.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TypeVar

from flexrr.lang import model as m

T = TypeVar("T")
MODALITY_REQUIREMENTS = (":multi-modality", ":modalities")


def flat_name(action: m.Action, modality: str) -> str:
    """The name of the flattened action for ``modality`` of ``action``."""
    if action.is_plain or modality == action.name:
        return action.name
    return f"{action.name}_{modality}"


@dataclass(frozen=True, slots=True)
class FlatteningMap:
    """Flattened action name → (MMA name, modality name)."""

    entries: tuple[tuple[str, str, str], ...]

    def lookup(self, flat: str) -> tuple[str, str] | None:
        for f, a, mod in self.entries:
            if f == flat:
                return a, mod
        return None

    def as_dict(self) -> dict[str, dict[str, str]]:
        return {f: {"action": a, "modality": mod} for f, a, mod in self.entries}


def flattening_map(domain: m.Domain) -> FlatteningMap:
    """The flattened names of every (action, modality) of ``domain``; raises ValueError on a clash."""
    entries: list[tuple[str, str, str]] = []
    seen: dict[str, tuple[str, str]] = {}
    names = {a.name for a in domain.actions}
    for a in domain.actions:
        for mod in a.modalities:
            flat = flat_name(a, mod.name)
            if flat in seen or (flat != a.name and flat in names):
                raise ValueError(
                    f"flattened name '{flat}' of {a.name} @{mod.name} clashes with another action"
                )
            seen[flat] = (a.name, mod.name)
            entries.append((flat, a.name, mod.name))
    return FlatteningMap(tuple(entries))


def flatten(domain: m.Domain) -> tuple[m.Domain, FlatteningMap]:
    """One plain action per modality, and the map back to (action, modality)."""
    fmap = flattening_map(domain)
    actions: list[m.Action] = []
    for a in domain.actions:
        for mod in a.modalities:
            actions.append(
                replace(
                    a,
                    name=flat_name(a, mod.name),
                    num_preconditions=(*a.num_preconditions, *mod.preconditions),
                    num_effects=(*a.num_effects, *mod.effects),
                    modalities=(m.Modality(m.DEFAULT_MODALITY),),
                )
            )
    requirements = tuple(r for r in domain.requirements if r not in MODALITY_REQUIREMENTS)
    return replace(domain, requirements=requirements, actions=tuple(actions)), fmap


# ---------------------------------------------------------------- compacting


def _rename_term(t: m.Term, names: dict[str, str]) -> m.Term:
    return m.Term(names.get(t.name, t.name)) if t.is_variable else t


def _rename_atom(a: m.Atom, names: dict[str, str]) -> m.Atom:
    return m.Atom(a.predicate, tuple(_rename_term(t, names) for t in a.args))


def _rename_expr(e: m.Expr, names: dict[str, str]) -> m.Expr:
    if isinstance(e, m.Number):
        return e
    if isinstance(e, m.FluentTerm):
        return m.FluentTerm(e.function, tuple(_rename_term(t, names) for t in e.args))
    return m.Op(e.op, tuple(_rename_expr(a, names) for a in e.args))


def _rename_condition(c: m.Condition, names: dict[str, str]) -> m.Condition:
    if isinstance(c, m.Literal):
        return m.Literal(_rename_atom(c.atom, names), c.positive)
    if isinstance(c, m.Equality):
        return m.Equality(_rename_term(c.left, names), _rename_term(c.right, names), c.positive)
    return m.Comparison(c.op, _rename_expr(c.lhs, names), _rename_expr(c.rhs, names))


def _rename_effect(e: m.NumericEffect, names: dict[str, str]) -> m.NumericEffect:
    fluent = _rename_expr(e.fluent, names)
    assert isinstance(fluent, m.FluentTerm)
    return m.NumericEffect(e.op, fluent, _rename_expr(e.expr, names))


def _signature(a: m.Action) -> tuple[object, ...]:
    """What must be equal for two plain actions to be modalities of one MMA (Def. 4's abstraction)."""
    names = {p.name: f"?x{i}" for i, p in enumerate(a.parameters)}
    if a.formulas or a.conditional:  # compound conditions and conditional effects: never grouped
        return (a.name,)
    return (
        tuple(p.types for p in a.parameters),
        frozenset(_rename_condition(c, names) for c in a.preconditions),
        frozenset(_rename_atom(x, names) for x in a.add),
        frozenset(_rename_atom(x, names) for x in a.delete),
        frozenset(_rename_condition(c, names) for c in a.over_all if not isinstance(c, m.Comparison)),
        tuple(_rename_condition(c, names) for c in a.over_all if isinstance(c, m.Comparison)),
    )


def _group_name(names: list[str]) -> tuple[str, list[str]]:
    """The MMA name and modality names for a group of plain action names (inverse of flat_name)."""
    candidates = set(names)
    for n in names:
        parts = n.split("_")
        candidates.update("_".join(parts[:k]) for k in range(1, len(parts)))
    for prefix in sorted(candidates, key=len, reverse=True):
        if all(n == prefix or n.startswith(prefix + "_") for n in names):
            mods = [prefix if n == prefix else n[len(prefix) + 1 :] for n in names]
            if len(set(mods)) == len(mods):
                return prefix, mods
    return names[0], list(names)


def _common_prefix(sequences: list[tuple[T, ...]]) -> tuple[T, ...]:
    prefix: list[T] = []
    for items in zip(*sequences, strict=False):
        if any(item != items[0] for item in items[1:]):
            break
        prefix.append(items[0])
    return tuple(prefix)


def compact(domain: m.Domain) -> m.Domain:
    """Group plain actions with the same abstraction into MMAs (Fig. 3.2, right to left)."""
    for a in domain.actions:
        if not a.is_plain:
            raise ValueError(f"action {a.name} already has modalities: compact a plain domain")
    groups: dict[tuple[object, ...], list[m.Action]] = {}
    for a in domain.actions:
        groups.setdefault(_signature(a), []).append(a)
    actions: list[m.Action] = []
    for group in groups.values():
        if len(group) == 1:
            actions.append(group[0])
            continue
        first = group[0]
        name, mod_names = _group_name([a.name for a in group])
        parts: list[tuple[tuple[m.Comparison, ...], tuple[m.NumericEffect, ...]]] = []
        for a in group:
            names = {p.name: q.name for p, q in zip(a.parameters, first.parameters, strict=True)}
            pre = tuple(
                _rename_condition(c, names) for c in (*a.num_preconditions, *a.modalities[0].preconditions)
            )
            eff = tuple(_rename_effect(e, names) for e in (*a.num_effects, *a.modalities[0].effects))
            parts.append((pre, eff))  # type: ignore[arg-type]
        # what every modality starts with is common to the MMA (flattening puts the common part first)
        common_pre = _common_prefix([pre for pre, _ in parts])
        common_eff = _common_prefix([eff for _, eff in parts])
        modalities = tuple(
            m.Modality(mod_name, pre[len(common_pre) :], eff[len(common_eff) :])
            for mod_name, (pre, eff) in zip(mod_names, parts, strict=True)
        )
        actions.append(
            replace(
                first, name=name, num_preconditions=common_pre, num_effects=common_eff, modalities=modalities
            )
        )
    requirements = domain.requirements
    if any(not a.is_plain for a in actions) and not set(requirements) & set(MODALITY_REQUIREMENTS):
        requirements = (*requirements, MODALITY_REQUIREMENTS[0])
    return replace(domain, requirements=requirements, actions=tuple(actions))
