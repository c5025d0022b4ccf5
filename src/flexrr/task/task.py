"""The grounded task (§3.2-3.3): atoms, fluents, ground actions with modalities, states.

Everything here is immutable. A :class:`State` holds the ids of the true
dynamic atoms and a tuple with the value of every dynamic fluent (``nan`` when
undefined); static atoms and fluents, which no action changes, were folded
into the actions at grounding and live in the :class:`Task`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from flexrr.lang.model import Domain, Problem
from flexrr.task.expr import NumCondition, NumEffect

DEFAULT_TOLERANCE = 1e-9


@dataclass(frozen=True, slots=True)
class State:
    """True dynamic atoms (ids) and the values of the dynamic fluents (by id)."""

    atoms: frozenset[int]
    values: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class Conjunct:
    """One alternative of a disjunctive condition: atoms true, atoms false, numeric conditions."""

    pos: frozenset[int]
    neg: frozenset[int]
    numeric: tuple[NumCondition, ...] = ()

    def holds_atoms(self, atoms: frozenset[int] | set[int]) -> bool:
        return self.pos <= atoms and self.neg.isdisjoint(atoms)

    def holds(self, atoms: frozenset[int] | set[int], values: Sequence[float], tol: float) -> bool:
        return self.holds_atoms(atoms) and all(c.holds(values, tol) for c in self.numeric)


@dataclass(frozen=True, slots=True)
class Clause:
    """A disjunction of conjuncts (a compound precondition or goal, in disjunctive normal form).

    Grounding expands quantifiers over the objects, folds static facts and keeps
    only clauses with two alternatives or more (one alternative is merged into
    the plain conjunctive part). ``text`` is the ground formula, for messages.
    """

    options: tuple[Conjunct, ...]
    text: str

    def holds_atoms(self, atoms: frozenset[int] | set[int]) -> bool:
        return any(o.holds_atoms(atoms) for o in self.options)

    def holds(self, atoms: frozenset[int] | set[int], values: Sequence[float], tol: float) -> bool:
        return any(o.holds(atoms, values, tol) for o in self.options)


@dataclass(frozen=True, slots=True)
class GroundConditional:
    """A conditional effect: it fires when one of ``condition``'s alternatives holds before the action.

    Its effects are common to every modality; ``undefined`` names a static
    fluent an effect reads that the problem leaves undefined (firing it makes
    the action inapplicable).
    """

    condition: tuple[Conjunct, ...]
    add: frozenset[int]
    delete: frozenset[int]
    effects: tuple[NumEffect, ...]
    text: str
    undefined: tuple[str, ...] = ()

    def fires(self, atoms: frozenset[int] | set[int], values: Sequence[float], tol: float) -> bool:
        return any(o.holds(atoms, values, tol) for o in self.condition)


@dataclass(frozen=True, slots=True)
class GroundModality:
    """A modality of a ground action: its numeric preconditions and effects (common parts included).

    ``blocked`` lists why the modality can never run (a static fluent it reads
    is undefined, a division by zero); grounding drops such modalities unless
    a plan asks for them.
    """

    name: str
    preconditions: tuple[NumCondition, ...]
    effects: tuple[NumEffect, ...]
    blocked: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class GroundAction:
    """A ground MMA: shared propositional part and its modalities (Def. 3).

    ``blocked`` lists static preconditions that are false (only actions bound
    from a plan have any: grounding keeps reachable actions only).
    """

    name: str
    schema: str
    args: tuple[str, ...]
    pre_pos: frozenset[int]
    pre_neg: frozenset[int]
    add: frozenset[int]
    delete: frozenset[int]
    modalities: tuple[GroundModality, ...]
    blocked: tuple[str, ...] = ()
    over_all_pos: frozenset[int] = frozenset()
    over_all_neg: frozenset[int] = frozenset()
    over_all_num: tuple[NumCondition, ...] = ()
    #: Disjunctive parts of the precondition (each must hold; empty for a conjunctive precondition).
    clauses: tuple[Clause, ...] = ()
    conditional: tuple[GroundConditional, ...] = ()

    def __post_init__(self) -> None:
        if not self.modalities:
            raise ValueError(f"{self.name} has no modality")

    def modality(self, name: str) -> GroundModality | None:
        for m in self.modalities:
            if m.name == name:
                return m
        return None


@dataclass(frozen=True, slots=True)
class Goal:
    """The goal: atoms that must hold, atoms that must not, numeric conditions; ``blocked`` = static false."""

    pos: frozenset[int]
    neg: frozenset[int]
    numeric: tuple[NumCondition, ...]
    blocked: tuple[str, ...] = ()
    clauses: tuple[Clause, ...] = ()


@dataclass(frozen=True, eq=False)
class Task:
    """A grounded MMPP (Def. 8): initial state, goal and the reachable ground actions."""

    domain: Domain
    problem: Problem
    atoms: tuple[str, ...]
    fluents: tuple[str, ...]
    static_atoms: frozenset[str]
    static_values: dict[str, float]
    actions: tuple[GroundAction, ...]
    init: State
    goal: Goal
    tolerance: float = DEFAULT_TOLERANCE
    atom_ids: dict[str, int] = field(init=False)
    fluent_ids: dict[str, int] = field(init=False)
    action_index: dict[str, GroundAction] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "atom_ids", {a: i for i, a in enumerate(self.atoms)})
        object.__setattr__(self, "fluent_ids", {f: i for i, f in enumerate(self.fluents)})
        object.__setattr__(self, "action_index", {a.name: a for a in self.actions})

    def atom_names(self, state: State) -> list[str]:
        """Every true atom of ``state``, static ones included, sorted."""
        return sorted({*(self.atoms[i] for i in state.atoms), *self.static_atoms})

    def fluent_values(self, state: State) -> dict[str, float | None]:
        """Every fluent's value in ``state`` (static ones included); ``None`` when undefined."""
        out: dict[str, float | None] = dict(self.static_values)
        for name, value in zip(self.fluents, state.values, strict=True):
            out[name] = None if math.isnan(value) else value
        return dict(sorted(out.items()))

    def value(self, state: State, fluent: str) -> float | None:
        """The value of ``fluent`` (dynamic or static) in ``state``, ``None`` if undefined or unknown."""
        fid = self.fluent_ids.get(fluent)
        if fid is not None:
            v = state.values[fid]
            return None if math.isnan(v) else v
        return self.static_values.get(fluent)
