"""The syntax tree of MMA-PDDL files, as the parser builds it.

Nodes record where they start in the file (:class:`Pos`) so that the checker
can locate every error. Names are lower case; nothing has been resolved yet:
the checker (:mod:`flexrr.lang.check`) turns these nodes into the typed model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union


@dataclass(frozen=True, slots=True)
class Pos:
    """A 1-based line and column in a source file."""

    line: int
    column: int


@dataclass(frozen=True, slots=True)
class STerm:
    """An object name or a ``?variable`` in an atom or a fluent."""

    text: str
    pos: Pos

    @property
    def is_variable(self) -> bool:
        return self.text.startswith("?")


@dataclass(frozen=True, slots=True)
class STyped:
    """A name (object, type or variable) with its declared type(s); () means ``object``."""

    name: str
    types: tuple[str, ...]
    pos: Pos


@dataclass(frozen=True, slots=True)
class SSkeleton:
    """A predicate or function declaration: name and typed parameters."""

    name: str
    params: tuple[STyped, ...]
    pos: Pos


# ---------------------------------------------------------------- expressions


@dataclass(frozen=True, slots=True)
class SNumber:
    value: float
    pos: Pos


@dataclass(frozen=True, slots=True)
class SFluent:
    """A function term ``(f a b)``; ``bare`` when written without parentheses."""

    name: str
    args: tuple[STerm, ...]
    pos: Pos
    bare: bool = False


@dataclass(frozen=True, slots=True)
class SArith:
    """An arithmetic term: op is one of ``+ - * /``; ``-`` with one argument negates."""

    op: str
    args: tuple[SExpr, ...]
    pos: Pos


@dataclass(frozen=True, slots=True)
class SVarExpr:
    """A ``?variable`` written where a number is expected (only legal for ``=`` on objects)."""

    term: STerm
    pos: Pos


SExpr = Union[SNumber, SFluent, SArith, SVarExpr]


# ---------------------------------------------------------------- conditions


@dataclass(frozen=True, slots=True)
class SAtom:
    predicate: str
    args: tuple[STerm, ...]
    pos: Pos


@dataclass(frozen=True, slots=True)
class SAnd:
    items: tuple[SCond, ...]
    pos: Pos


@dataclass(frozen=True, slots=True)
class SNot:
    item: SCond
    pos: Pos


@dataclass(frozen=True, slots=True)
class SOr:
    items: tuple[SCond, ...]
    pos: Pos


@dataclass(frozen=True, slots=True)
class SImply:
    left: SCond
    right: SCond
    pos: Pos


@dataclass(frozen=True, slots=True)
class SQuantified:
    """``(forall (vars) body)`` (``universal``) or ``(exists (vars) body)``."""

    universal: bool
    params: tuple[STyped, ...]
    body: SCond
    pos: Pos


@dataclass(frozen=True, slots=True)
class SCompare:
    op: str
    lhs: SExpr
    rhs: SExpr
    pos: Pos


@dataclass(frozen=True, slots=True)
class SModalityCond:
    """An inline ``(safe: ...)`` block of conditions (thesis App. C)."""

    modality: str
    items: tuple[SCond, ...]
    pos: Pos


SCond = Union[SAtom, SAnd, SNot, SOr, SImply, SQuantified, SCompare, SModalityCond]


# ---------------------------------------------------------------- effects


@dataclass(frozen=True, slots=True)
class SAndEff:
    items: tuple[SEff, ...]
    pos: Pos


@dataclass(frozen=True, slots=True)
class SAdd:
    atom: SAtom
    pos: Pos


@dataclass(frozen=True, slots=True)
class SDel:
    atom: SAtom
    pos: Pos


@dataclass(frozen=True, slots=True)
class SNumEff:
    op: str
    fluent: SFluent
    expr: SExpr
    pos: Pos


@dataclass(frozen=True, slots=True)
class SModalityEff:
    modality: str
    items: tuple[SEff, ...]
    pos: Pos


@dataclass(frozen=True, slots=True)
class SWhen:
    """``(when condition effect)``."""

    condition: SCond
    effect: SEff
    pos: Pos


@dataclass(frozen=True, slots=True)
class SForallEff:
    """``(forall (vars) effect)``."""

    params: tuple[STyped, ...]
    effect: SEff
    pos: Pos


SEff = Union[SAndEff, SAdd, SDel, SNumEff, SModalityEff, SWhen, SForallEff]


# ---------------------------------------------------------------- actions, domains, problems


@dataclass(frozen=True, slots=True)
class SModalityDef:
    """A canonical ``(name :precondition ... :effect ...)`` modality."""

    name: str
    precondition: SCond | None
    effect: SEff | None
    pos: Pos


@dataclass(frozen=True, slots=True)
class SField:
    """One ``:keyword value`` field of an action, before the action is assembled (its value: a subclass)."""

    keyword: str
    pos: Pos


@dataclass(frozen=True, slots=True)
class SParametersField(SField):
    value: tuple[STyped, ...]


@dataclass(frozen=True, slots=True)
class SCondField(SField):
    """``:precondition``."""

    value: SCond


@dataclass(frozen=True, slots=True)
class SEffField(SField):
    """``:effect``."""

    value: SEff


@dataclass(frozen=True, slots=True)
class SCondsField(SField):
    """``:numprecondition`` and ``:condition`` (over all)."""

    value: tuple[SCond, ...]


@dataclass(frozen=True, slots=True)
class SEffsField(SField):
    """``:numeffect``."""

    value: tuple[SEff, ...]


@dataclass(frozen=True, slots=True)
class SModalitiesField(SField):
    """``:modalities`` with canonical definitions."""

    value: tuple[SModalityDef, ...]


@dataclass(frozen=True, slots=True)
class SModalityNamesField(SField):
    """``:modalities (name ...)``, the modalities then labelled inline."""

    value: tuple[tuple[str, Pos], ...]


@dataclass(frozen=True, slots=True)
class SAction:
    name: str
    fields: tuple[SField, ...]
    pos: Pos


@dataclass(frozen=True, slots=True)
class SDomain:
    name: str
    requirements: tuple[tuple[str, Pos], ...]
    types: tuple[STyped, ...]
    constants: tuple[STyped, ...]
    predicates: tuple[SSkeleton, ...]
    functions: tuple[SSkeleton, ...]
    actions: tuple[SAction, ...]
    sections: tuple[tuple[str, Pos], ...]
    pos: Pos


@dataclass(frozen=True, slots=True)
class SProblem:
    name: str
    domain_name: str
    domain_pos: Pos
    requirements: tuple[tuple[str, Pos], ...]
    objects: tuple[STyped, ...]
    init_atoms: tuple[SAtom, ...]
    init_values: tuple[tuple[SFluent, SNumber], ...]
    goal: SCond | None
    metric: tuple[str, SExpr, Pos] | None
    sections: tuple[tuple[str, Pos], ...]
    pos: Pos
