"""The typed, lifted model of an MMA domain and problem (Def. 1-3 of the thesis).

The checker builds these objects from the syntax tree once every name, type
and arity has been resolved; grounding and writing read them. A plain PDDL
action is an MMA with one modality named ``default`` whose numeric
conditions and effects stay in the action's common part.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

from flexrr.lang.syntax import Pos

DEFAULT_MODALITY = "default"


@dataclass(frozen=True, slots=True)
class Term:
    """A ``?variable`` of an action or an object constant."""

    name: str

    @property
    def is_variable(self) -> bool:
        return self.name.startswith("?")


@dataclass(frozen=True, slots=True)
class Number:
    value: float


@dataclass(frozen=True, slots=True)
class FluentTerm:
    """A numeric fluent ``(function args...)``."""

    function: str
    args: tuple[Term, ...]


@dataclass(frozen=True, slots=True)
class Op:
    """Arithmetic: ``+`` and ``*`` n-ary, ``-`` binary or unary (negation), ``/`` binary."""

    op: str
    args: tuple[Expr, ...]


Expr = Union[Number, FluentTerm, Op]


@dataclass(frozen=True, slots=True)
class Atom:
    predicate: str
    args: tuple[Term, ...]


@dataclass(frozen=True, slots=True)
class Literal:
    atom: Atom
    positive: bool = True


@dataclass(frozen=True, slots=True)
class Equality:
    """``(= ?x ?y)`` on objects, or its negation."""

    left: Term
    right: Term
    positive: bool = True


COMPARISONS = ("<", "<=", "=", ">=", ">")
NEGATED_COMPARISON = {"<": ">=", "<=": ">", ">": "<=", ">=": "<"}


@dataclass(frozen=True, slots=True)
class Comparison:
    op: str
    lhs: Expr
    rhs: Expr

    def __post_init__(self) -> None:
        if self.op not in COMPARISONS:
            raise ValueError(f"unknown comparison {self.op!r}")


ASSIGN_OPS = ("assign", "increase", "decrease", "scale-up", "scale-down")


@dataclass(frozen=True, slots=True)
class NumericEffect:
    op: str
    fluent: FluentTerm
    expr: Expr

    def __post_init__(self) -> None:
        if self.op not in ASSIGN_OPS:
            raise ValueError(f"unknown assignment {self.op!r}")


Condition = Union[Literal, Equality, Comparison]


@dataclass(frozen=True, slots=True)
class And:
    """A conjunction inside a formula (negation normal form)."""

    items: tuple[Formula, ...]


@dataclass(frozen=True, slots=True)
class Or:
    """A disjunction (``or``, ``imply`` and negated ``and``/``=`` end up here in negation normal form)."""

    items: tuple[Formula, ...]


@dataclass(frozen=True, slots=True)
class Quantified:
    """``forall`` (``universal``) or ``exists`` over typed variables; expanded over the objects at grounding."""

    universal: bool
    parameters: tuple[Parameter, ...]
    body: Formula


#: A condition in negation normal form: ``not`` only on atoms and object equalities (a negated
#: comparison is the opposite comparison, a negated numeric ``=`` a disjunction of ``<`` and ``>``).
Formula = Union[Literal, Equality, Comparison, And, Or, Quantified]


def junction(conjunction: bool, items: tuple[Formula, ...]) -> Formula:
    """``and``/``or`` of ``items``, nested ones of the same kind merged, a single item unwrapped."""
    kind = And if conjunction else Or
    flat: list[Formula] = []
    for item in items:
        flat.extend(item.items if isinstance(item, kind) else (item,))
    return flat[0] if len(flat) == 1 else kind(tuple(flat))


@dataclass(frozen=True, slots=True)
class ConditionalEffect:
    """``(forall (params) (when (and condition...) effects))``: nested ``forall``/``when`` flattened.

    ``parameters`` are the ``forall`` variables (none for a plain ``when``); an empty ``condition``
    is a ``forall`` without ``when``. The effects are common to every modality of the action.
    """

    parameters: tuple[Parameter, ...]
    condition: tuple[Formula, ...]
    add: tuple[Atom, ...]
    delete: tuple[Atom, ...]
    num_effects: tuple[NumericEffect, ...]
    pos: Pos = field(default=Pos(1, 1), compare=False)


@dataclass(frozen=True, slots=True)
class Modality:
    """One execution modality: numeric preconditions and effects only (Def. 3)."""

    name: str
    preconditions: tuple[Comparison, ...] = ()
    effects: tuple[NumericEffect, ...] = ()


@dataclass(frozen=True, slots=True)
class Parameter:
    name: str
    types: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Action:
    """A multi-modality action schema.

    ``preconditions`` and ``add``/``delete`` are the propositional part shared by
    every modality; ``num_preconditions`` and ``num_effects`` are numeric parts
    common to every modality (App. C's ``refuel``); ``over_all`` holds the
    invariant conditions that the action supervisor (ActS) checks while the
    action runs.
    """

    name: str
    parameters: tuple[Parameter, ...]
    preconditions: tuple[Literal | Equality, ...]
    num_preconditions: tuple[Comparison, ...]
    add: tuple[Atom, ...]
    delete: tuple[Atom, ...]
    num_effects: tuple[NumericEffect, ...]
    modalities: tuple[Modality, ...]
    over_all: tuple[Condition, ...] = ()
    pos: Pos = field(default=Pos(1, 1), compare=False)
    #: Conjuncts of the precondition that are not literals or comparisons (``or``, ``forall``, ...).
    formulas: tuple[Formula, ...] = ()
    conditional: tuple[ConditionalEffect, ...] = ()

    def __post_init__(self) -> None:
        if not self.modalities:
            raise ValueError(f"action {self.name} has no modality")
        names = [m.name for m in self.modalities]
        if len(set(names)) != len(names):
            raise ValueError(f"action {self.name} has duplicate modalities")

    @property
    def is_plain(self) -> bool:
        """True when the action has a single modality (an ordinary PDDL action)."""
        return len(self.modalities) == 1

    def modality(self, name: str) -> Modality | None:
        for m in self.modalities:
            if m.name == name:
                return m
        return None


@dataclass(frozen=True, slots=True)
class Signature:
    """A predicate or function: its name and parameter (name, types)."""

    name: str
    parameters: tuple[Parameter, ...]

    @property
    def arity(self) -> int:
        return len(self.parameters)


@dataclass(frozen=True, slots=True)
class Domain:
    name: str
    requirements: tuple[str, ...]
    types: tuple[tuple[str, str], ...]  # (type, parent) in declaration order
    constants: tuple[tuple[str, str], ...]  # (object, type)
    predicates: tuple[Signature, ...]
    functions: tuple[Signature, ...]
    actions: tuple[Action, ...]
    path: str = field(default="<domain>", compare=False)
    #: What the checker accepted but the user should hear about (``file:line:col: warning: ...``).
    warnings: tuple[str, ...] = field(default=(), compare=False)

    def action(self, name: str) -> Action | None:
        for a in self.actions:
            if a.name == name:
                return a
        return None

    def parent_map(self) -> dict[str, str]:
        return dict(self.types)

    def is_subtype(self, child: str, ancestor: str) -> bool:
        parents = self.parent_map()
        seen: set[str] = set()
        current: str | None = child
        while current is not None and current not in seen:
            if current == ancestor:
                return True
            seen.add(current)
            current = parents.get(current, "object" if current != "object" else None)
        return ancestor == "object"

    def static_predicates(self) -> frozenset[str]:
        """Predicates that no action adds or deletes."""
        changed = {
            a.predicate
            for act in self.actions
            for a in (*act.add, *act.delete, *(x for c in act.conditional for x in (*c.add, *c.delete)))
        }
        return frozenset(p.name for p in self.predicates if p.name not in changed)

    def static_functions(self) -> frozenset[str]:
        """Functions that no numeric effect of any modality assigns."""
        changed = {
            e.fluent.function
            for act in self.actions
            for e in (
                *act.num_effects,
                *(e for m in act.modalities for e in m.effects),
                *(e for c in act.conditional for e in c.num_effects),
            )
        }
        return frozenset(f.name for f in self.functions if f.name not in changed)


@dataclass(frozen=True, slots=True)
class Metric:
    direction: str  # "minimize" | "maximize"
    expr: Expr


@dataclass(frozen=True, slots=True)
class Problem:
    name: str
    domain_name: str
    objects: tuple[tuple[str, str], ...]  # (object, type), problem objects only
    init_atoms: tuple[Atom, ...]
    init_values: tuple[tuple[FluentTerm, float], ...]
    goal: tuple[Condition, ...]
    metric: Metric | None = None
    path: str = field(default="<problem>", compare=False)
    #: Conjuncts of the goal that are not literals or comparisons (``or``, ``forall``, ...).
    goal_formulas: tuple[Formula, ...] = ()
    warnings: tuple[str, ...] = field(default=(), compare=False)
