"""The ActS knowledge base (thesis §9.3, Fig. 9.5's KB): its typed model and the loader of ``.kb`` files.

One file per domain (``domains/<name>/acts.kb``) holds named constants, the
status variables with the ranges of the ``attitude`` abstraction, and for each
durative action its modality settings (the speed of each modality), its
interpretative rules ``condition -> event`` and its chronicles, written in the
thesis' own syntax (Figs. 9.3, 9.4) plus one ``ask DIRECTION`` line saying
which way the recognised situation asks the modality to move. The grammar is
``kb.lark``; nothing read is evaluated as code: conditions become the small
tree of this module, which :mod:`flexrr.acts.interpret` compiles.

Every mistake is an :class:`~flexrr.errors.InputError` at ``file:line:col``:
syntax, an unknown status variable, an undefined constant, an event that no
rule produces, chronicle constraints that can never hold, speeds out of order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Union

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from flexrr.errors import InputError
from flexrr.lang.parse import read_text

KB_FILE = "acts.kb"


class Direction(Enum):
    """Which way a recognised chronicle asks the modality to move (in speed order)."""

    SLOW_DOWN = "slow-down"
    RESTORE_NOMINAL = "restore-nominal"
    SPEED_UP = "speed-up"


class Quality(Enum):
    """The values of the ``attitude`` abstraction operator (§9.4.1)."""

    NOMINAL = "nominal"
    BORDER = "border"
    NON_NOMINAL = "non-nominal"


QUALITIES = (Quality.NOMINAL, Quality.BORDER, Quality.NON_NOMINAL)  # index = severity code


@dataclass(frozen=True, slots=True)
class StatusVariable:
    """A status variable (a sample fluent) and the ranges its ``attitude`` abstraction uses."""

    name: str
    nominal: tuple[float, float]
    border: tuple[float, float]

    def __post_init__(self) -> None:
        (nl, nh), (bl, bh) = self.nominal, self.border
        if not (bl <= nl <= nh <= bh):
            raise ValueError(f"status {self.name}: the nominal range must lie inside the border range")

    def severity(self, x: float) -> int:
        """0 nominal, 1 border, 2 non-nominal (the index in :data:`QUALITIES`)."""
        if self.nominal[0] <= x <= self.nominal[1]:
            return 0
        if self.border[0] <= x <= self.border[1]:
            return 1
        return 2


@dataclass(frozen=True, slots=True)
class ModalitySetting:
    """The device settings of one modality of a durative action (``speed`` in m/s at least)."""

    name: str
    settings: tuple[tuple[str, float], ...]

    @property
    def speed(self) -> float:
        return dict(self.settings)["speed"]


@dataclass(frozen=True, slots=True)
class EventTerm:
    """An internal event ``name[arg, ...]``."""

    name: str
    args: tuple[str, ...] = ()

    def text(self) -> str:
        return f"{self.name}[{', '.join(self.args)}]" if self.args else self.name


# --- rule conditions -------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Const:
    value: float


@dataclass(frozen=True, slots=True)
class Value:
    """The current value of status variable ``index``."""

    index: int


@dataclass(frozen=True, slots=True)
class Derivative:
    """The current derivative ``d(x)`` of status variable ``index`` (per second)."""

    index: int


@dataclass(frozen=True, slots=True)
class Abs:
    arg: Quantity


Quantity = Union[Const, Value, Derivative, Abs]


@dataclass(frozen=True, slots=True)
class Compare:
    op: str
    lhs: Quantity
    rhs: Quantity


@dataclass(frozen=True, slots=True)
class QualityIn:
    """``attitude(x, [t-Δ, t])`` is one of ``qualities``; ``slot`` indexes :attr:`KnowledgeBase.abstractions`."""

    slot: int
    qualities: frozenset[Quality]


@dataclass(frozen=True, slots=True)
class AllOf:
    parts: tuple[Condition, ...]


@dataclass(frozen=True, slots=True)
class AnyOf:
    parts: tuple[Condition, ...]


@dataclass(frozen=True, slots=True)
class Not:
    part: Condition


Condition = Union[Compare, QualityIn, AllOf, AnyOf, Not]


@dataclass(frozen=True, slots=True)
class Abstraction:
    """``attitude(variable, [t-delta, t])``: the worst quality of the variable over the last ``delta`` seconds."""

    variable: int
    delta: float


@dataclass(frozen=True, slots=True)
class Rule:
    """An interpretative rule ``condition -> event`` (§9.4.1)."""

    condition: Condition
    event: EventTerm
    line: int = field(default=0, compare=False)


# --- chronicles ------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Pattern:
    """``event(E[args], tk)``: an event the chronicle waits for, at time variable ``var``."""

    event: EventTerm
    var: str


@dataclass(frozen=True, slots=True)
class Difference:
    """``t[j] - t[i] <= bound`` (``<`` when strict), on pattern indices."""

    i: int
    j: int
    bound: float
    strict: bool

    def holds(self, times: tuple[float, ...]) -> bool:
        d = times[self.j] - times[self.i]
        return d < self.bound if self.strict else d <= self.bound


@dataclass(frozen=True, slots=True)
class Occurs:
    """``occurs((minimum, +oo), E, (t, t+window))``: at least ``minimum`` E's within ``window`` seconds."""

    minimum: int
    event: EventTerm
    window: float


@dataclass(frozen=True, slots=True)
class Chronicle:
    """A chronicle (Dousson): event patterns and temporal constraints, or counting constraints.

    A chronicle either waits for event patterns linked by difference
    constraints (Fig. 9.3) or counts occurrences over a sliding window
    (Fig. 9.4); ``direction`` is what its recognition asks of the modality.
    """

    name: str
    direction: Direction
    patterns: tuple[Pattern, ...] = ()
    constraints: tuple[Difference, ...] = ()
    occurs: tuple[Occurs, ...] = ()
    emitted: EventTerm | None = None

    def __post_init__(self) -> None:
        if bool(self.patterns) == bool(self.occurs):
            raise ValueError(f"chronicle {self.name}: give event patterns or occurs constraints (one kind)")

    def emitted_text(self) -> str:
        return self.emitted.text() if self.emitted is not None else self.name


@dataclass(frozen=True, slots=True)
class ActionKnowledge:
    """What ActS knows of one durative action type: mods(a) with settings, rules(a), chrons(a)."""

    name: str
    modalities: tuple[ModalitySetting, ...]
    rules: tuple[Rule, ...]
    chronicles: tuple[Chronicle, ...]

    def modality(self, name: str) -> ModalitySetting | None:
        for m in self.modalities:
            if m.name == name:
                return m
        return None


@dataclass(frozen=True)
class KnowledgeBase:
    """The knowledge base of one domain (Fig. 9.5), as loaded from its ``.kb`` file."""

    path: str
    constants: dict[str, float]
    variables: tuple[StatusVariable, ...]
    abstractions: tuple[Abstraction, ...]
    actions: dict[str, ActionKnowledge]

    def action(self, name: str) -> ActionKnowledge:
        found = self.actions.get(name)
        if found is None:
            raise KeyError(f"{self.path}: no knowledge of action {name!r} (known: {', '.join(self.actions)})")
        return found

    @property
    def history_span(self) -> float:
        """The longest window an abstraction looks back over: the history H the estimator must keep."""
        return max((a.delta for a in self.abstractions), default=0.0)


# --- loading ---------------------------------------------------------------


@lru_cache(maxsize=1)
def _parser() -> Lark:
    grammar = resources.files("flexrr.acts").joinpath("kb.lark").read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", propagate_positions=True, maybe_placeholders=False)


def knowledge_path(name_or_path: str | Path) -> Path:
    """A ``.kb`` path as given, the ``acts.kb`` next to a domain file, or the one of a shipped domain.

    A shipped variant folder ``NAME-VARIANT`` (``rover-acts``) without its own
    ``acts.kb`` shares the knowledge of ``NAME``.
    """
    p = Path(name_or_path)
    if p.is_file() and p.suffix != ".pddl":
        return p
    if p.suffix == ".pddl":
        folder = p.parent
    elif p.is_dir():
        folder = p
    else:
        folder = Path(str(resources.files("flexrr.domains"))) / str(name_or_path)
    candidate = folder / KB_FILE
    shipped = Path(str(resources.files("flexrr.domains"))).resolve()
    if not candidate.is_file() and folder.resolve().parent == shipped and "-" in folder.name:
        shared = shipped / folder.name.split("-", 1)[0] / KB_FILE
        if shared.is_file():
            return shared
    return candidate


def load_knowledge(name_or_path: str | Path) -> KnowledgeBase:
    """Load and check the knowledge base of a shipped domain (``"rover"``) or of a file."""
    path = knowledge_path(name_or_path)
    if not path.is_file():
        raise InputError(str(name_or_path), 1, 1, f"no ActS knowledge base ({KB_FILE}) for this domain")
    return parse_knowledge(read_text(path, "an ActS knowledge base"), str(path))


def parse_knowledge(text: str, path: str = "<kb>") -> KnowledgeBase:
    """Parse and check the text of a knowledge base; ``path`` names it in errors."""
    try:
        tree = _parser().parse(text)
    except UnexpectedInput as exc:
        raise _syntax_error(exc, path, text) from None
    return _Checker(path).build(tree)


def _syntax_error(exc: UnexpectedInput, path: str, text: str) -> InputError:
    if isinstance(exc, UnexpectedToken):
        token = exc.token
        if token.type == "$END":
            lines = text.splitlines() or [""]
            return InputError(path, len(lines), len(lines[-1]) + 1, "unexpected end of file")
        expected = ", ".join(sorted(_terminal_text(n) for n in exc.accepts or exc.expected))
        return InputError(
            path, token.line or 1, token.column or 1, f"unexpected '{token}'; expected {expected}"
        )
    if isinstance(exc, UnexpectedCharacters):
        return InputError(
            path, exc.line, exc.column, f"unexpected character '{text[exc.pos_in_stream or 0]}'"
        )
    if isinstance(exc, UnexpectedEOF):
        lines = text.splitlines() or [""]
        return InputError(path, len(lines), len(lines[-1]) + 1, "unexpected end of file")
    return InputError(path, getattr(exc, "line", 1) or 1, getattr(exc, "column", 1) or 1, str(exc))


def _terminal_text(name: str) -> str:
    if name == "$END":
        return "end of file"
    try:
        pattern = _parser().get_terminal(name).pattern
    except KeyError:
        return name.lower()
    if pattern.type == "str":
        return f"'{pattern.value}'"
    return {"WORD": "a time variable or constant", "NAME": "a name", "NUMBER": "a number"}.get(
        name, name.lower()
    )


def _tok(node: Any) -> Token:
    """A tree child that the grammar makes a token."""
    assert isinstance(node, Token)
    return node


def _pos(node: Tree[Any] | Token) -> tuple[int, int]:
    if isinstance(node, Token):
        return node.line or 1, node.column or 1
    meta = node.meta
    return (getattr(meta, "line", 1) or 1), (getattr(meta, "column", 1) or 1)


def _number(token: Any, path: str) -> float:
    value = float(_tok(token))
    if not math.isfinite(value):
        raise InputError(path, *_pos(token), f"{token} is not a finite number")
    return value


class _Checker:
    """Resolves names, builds the typed model, and reports what is wrong where it is written."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.constants: dict[str, float] = {}
        self.variables: dict[str, int] = {}
        self.variable_list: list[StatusVariable] = []
        self.abstractions: dict[Abstraction, int] = {}

    def error(self, node: Tree[Any] | Token, message: str) -> InputError:
        return InputError(self.path, *_pos(node), message)

    def build(self, tree: Tree[Any]) -> KnowledgeBase:
        actions: dict[str, ActionKnowledge] = {}
        for item in tree.children:
            if item.data == "constant":
                self.constant(item)
            elif item.data == "status":
                self.status(item)
            else:
                name_token = item.children[0]
                if str(name_token) in actions:
                    raise self.error(name_token, f"action {name_token} is described twice")
                actions[str(name_token)] = self.action(item)
        if not actions:
            raise InputError(self.path, 1, 1, "the knowledge base describes no action")
        return KnowledgeBase(
            self.path, dict(self.constants), tuple(self.variable_list), tuple(self.abstractions), actions
        )

    def constant(self, item: Tree[Any]) -> None:
        name, value = item.children
        if str(name) in self.constants:
            raise self.error(name, f"constant {name} is defined twice")
        self.constants[str(name)] = _number(value, self.path)

    def status(self, item: Tree[Any]) -> None:
        name, nominal, border = item.children
        if str(name) in self.variables:
            raise self.error(name, f"status variable {name} is declared twice")
        ranges = [tuple(_number(t, self.path) for t in r.children) for r in (nominal, border)]
        for r, node in zip(ranges, (nominal, border), strict=True):
            if r[0] > r[1]:
                raise self.error(node, "empty range: the lower end is above the upper one")
        try:
            variable = StatusVariable(str(name), (ranges[0][0], ranges[0][1]), (ranges[1][0], ranges[1][1]))
        except ValueError as exc:
            raise self.error(border, str(exc)) from None
        self.variables[str(name)] = len(self.variable_list)
        self.variable_list.append(variable)

    def bound(self, node: Tree[Any] | Token) -> float:
        """A number or a named constant (``number`` / ``constant_ref`` trees, or a bare token)."""
        token = node.children[0] if isinstance(node, Tree) else node
        assert isinstance(token, Token)
        if (isinstance(node, Tree) and node.data == "number") or token.type == "NUMBER":
            return _number(token, self.path)
        if str(token) not in self.constants:
            raise self.error(token, f"undefined constant {token}")
        return self.constants[str(token)]

    def action(self, item: Tree[Any]) -> ActionKnowledge:
        name = str(item.children[0])
        modalities: list[ModalitySetting] = []
        rules: list[Rule] = []
        chronicles: list[Chronicle] = []
        members = item.children[1:]
        for member in members:
            if member.data == "modality":
                modalities.append(self.modality(member, modalities))
        self.check_speeds(item, modalities)
        for member in members:
            if member.data == "rule":
                rules.append(self.rule(member))
        produced = {r.event for r in rules}
        for member in members:
            if member.data == "chronicle":
                if any(c.name == str(member.children[0]) for c in chronicles):
                    raise self.error(member.children[0], f"chronicle {member.children[0]} is defined twice")
                chronicles.append(self.chronicle(member, produced))
        return ActionKnowledge(name, tuple(modalities), tuple(rules), tuple(chronicles))

    def modality(self, member: Tree[Any], seen: list[ModalitySetting]) -> ModalitySetting:
        name = member.children[0]
        if any(m.name == str(name) for m in seen):
            raise self.error(name, f"modality {name} is described twice")
        settings: dict[str, float] = {}
        for setting in member.children[1:]:
            key, value = setting.children
            settings[str(key)] = self.bound(value)
        if "speed" not in settings:
            raise self.error(name, f"modality {name} has no speed setting")
        if not settings["speed"] > 0:
            raise self.error(name, f"modality {name}: the speed must be positive")
        return ModalitySetting(str(name), tuple(settings.items()))

    def check_speeds(self, item: Tree[Any], modalities: list[ModalitySetting]) -> None:
        if not modalities:
            raise self.error(item.children[0], f"action {item.children[0]} has no modality settings")
        speeds = [m.speed for m in modalities]
        if len(set(speeds)) != len(speeds):
            raise self.error(item.children[0], f"action {item.children[0]}: two modalities share a speed")
        by_name = {m.name: m.speed for m in modalities}
        known = [by_name[n] for n in ("safe", "cruise", "agile") if n in by_name]
        if known != sorted(known):
            raise self.error(item.children[0], "speeds must grow safe < cruise < agile")

    def rule(self, member: Tree[Any]) -> Rule:
        condition, event = member.children
        return Rule(self.condition(condition), self.event(event), _pos(member)[0])

    def event(self, node: Tree[Any]) -> EventTerm:
        name, *args = node.children
        return EventTerm(str(name), tuple(str(a) for a in args))

    def condition(self, node: Tree[Any]) -> Condition:
        kind = node.data
        if kind == "or_cond":
            return AnyOf(tuple(self.condition(c) for c in node.children))
        if kind == "and_cond":
            return AllOf(tuple(self.condition(c) for c in node.children))
        if kind == "negation":
            return Not(self.condition(node.children[0]))
        if kind == "always":
            return AllOf(())
        if kind == "compare":
            lhs, op, rhs = node.children
            return Compare(str(op), self.quantity(lhs), self.quantity(rhs))
        if kind in ("quality_is", "quality_in"):
            return self.quality(node)
        raise self.error(node, f"unexpected condition {kind}")  # pragma: no cover - grammar exhaustive

    def quality(self, node: Tree[Any]) -> QualityIn:
        abstraction, *rest = node.children
        variable, now1, delta, now2 = abstraction.children
        if str(now1) != str(now2):
            raise self.error(now2, f"the window must end at {now1}: write [{now1}-D, {now1}]")
        delta_value = self.bound(delta)
        if not delta_value >= 0:
            raise self.error(now1, "the window length must not be negative")
        index = self.variable(variable)
        slot = self.abstractions.setdefault(Abstraction(index, delta_value), len(self.abstractions))
        if node.data == "quality_is":
            op, quality = rest
            chosen = {Quality(str(quality))}
            if str(op) == "!=":
                chosen = set(QUALITIES) - chosen
        else:
            chosen = {Quality(str(q)) for q in rest}
        return QualityIn(slot, frozenset(chosen))

    def variable(self, token: Any) -> int:
        index = self.variables.get(str(token))
        if index is None:
            known = ", ".join(self.variables) or "none declared"
            raise self.error(token, f"unknown status variable {token} (declared: {known})")
        return index

    def quantity(self, node: Tree[Any]) -> Quantity:
        kind = node.data
        token = node.children[0]
        if kind == "number":
            return Const(_number(token, self.path))
        if kind == "name_ref":
            if str(token) in self.constants:
                return Const(self.constants[str(token)])
            if str(token) in self.variables:
                return Value(self.variables[str(token)])
            raise self.error(token, f"unknown status variable or undefined constant {token}")
        if kind == "derivative":
            return Derivative(self.variable(token))
        return Abs(self.quantity(token))

    def chronicle(self, member: Tree[Any], produced: set[EventTerm]) -> Chronicle:
        name_token, *parts = member.children
        response = parts.pop()
        patterns: list[Pattern] = []
        for part in parts:
            if isinstance(part, Tree) and part.data == "pattern":
                term, var = part.children
                event = self.known_event(term, produced)
                if any(p.var == str(var) for p in patterns):
                    raise self.error(var, f"time variable {var} names two events")
                patterns.append(Pattern(event, str(var)))
        index = {p.var: i for i, p in enumerate(patterns)}
        constraints: list[Difference] = []
        occurs: list[Occurs] = []
        for part in parts:
            if not isinstance(part, Tree) or part.data == "pattern":
                continue
            if part.data == "order":
                constraints.extend(self.order(part, index))
            elif part.data == "difference":
                constraints.extend(self.difference(part, index))
            else:
                occurs.append(self.occurs(part, index, produced))
        if patterns and occurs:
            raise self.error(name_token, "a chronicle mixing event patterns and occurs is not supported")
        if not patterns and not occurs:
            raise self.error(name_token, f"chronicle {name_token} waits for nothing")
        direction, emitted = self.response(name_token, response)
        _check_consistent(self, name_token, len(patterns), constraints)
        return Chronicle(
            str(name_token), direction, tuple(patterns), tuple(constraints), tuple(occurs), emitted
        )

    def known_event(self, term: Tree[Any], produced: set[EventTerm]) -> EventTerm:
        event = self.event(term)
        if event not in produced:
            known = ", ".join(sorted(e.text() for e in produced)) or "none"
            raise self.error(term, f"unknown event {event.text()}: no rule produces it (rules give: {known})")
        return event

    def time_var(self, token: Any, index: dict[str, int]) -> int:
        if str(token) not in index:
            raise self.error(token, f"unknown time variable {token} (the events bind: {', '.join(index)})")
        return index[str(token)]

    def order(self, part: Tree[Any], index: dict[str, int]) -> list[Difference]:
        items = part.children
        out = []
        for k in range(0, len(items) - 2, 2):
            a, op, b = items[k], items[k + 1], items[k + 2]
            # a < b  is  a - b < 0
            out.append(Difference(self.time_var(b, index), self.time_var(a, index), 0.0, str(op) == "<"))
        return out

    def difference(self, part: Tree[Any], index: dict[str, int]) -> list[Difference]:
        later_token, earlier_token, op_token, bound_node = part.children
        j, i = self.time_var(later_token, index), self.time_var(earlier_token, index)
        bound = self.bound(bound_node)
        op = str(op_token)
        if op == "!=":
            raise self.error(op_token, "'!=' between times is not supported")
        out = []
        if op in ("<", "<=", "=="):
            out.append(Difference(i, j, bound, op == "<"))
        if op in (">", ">=", "=="):
            out.append(Difference(j, i, -bound, op == ">"))
        return out

    def occurs(self, part: Tree[Any], index: dict[str, int], produced: set[EventTerm]) -> Occurs:
        low, upper, term, start, start2, width = part.children
        minimum = self.bound(low)
        if minimum != int(minimum) or minimum < 1:
            raise self.error(part, "the least number of occurrences must be a whole number >= 1")
        if not (isinstance(upper.children[0], Token) and upper.children[0].type == "INFINITY"):
            raise self.error(
                upper, "only (N, +oo) counts are supported: an upper bound needs the window to close"
            )
        if str(start) != str(start2):
            raise self.error(start2, f"the window must be ({start}, {start}+W)")
        if str(start) in index:
            raise self.error(start, "occurs windows anchored on an event's time are not supported")
        window = self.bound(width)
        if not window >= 0:
            raise self.error(width, "the window length must not be negative")
        return Occurs(int(minimum), self.known_event(term, produced), window)

    def response(self, name: Any, response: Tree[Any]) -> tuple[Direction, EventTerm | None]:
        direction: Direction | None = None
        emitted: EventTerm | None = None
        for part in response.children:
            if not isinstance(part, Tree):
                continue
            if part.data == "emit":
                emitted = self.event(part.children[0])
            else:
                token = part.children[0]
                if direction is not None:
                    raise self.error(token, "a chronicle asks for one direction only")
                try:
                    direction = Direction(str(token))
                except ValueError:
                    choices = ", ".join(d.value for d in Direction)
                    raise self.error(token, f"unknown direction {token} (expected {choices})") from None
        if direction is None:
            raise self.error(
                name, f"chronicle {name} does not say which way to go: add 'ask slow-down' or similar"
            )
        return direction, emitted


def _check_consistent(checker: _Checker, name: Any, n: int, constraints: list[Difference]) -> None:
    """Reject constraints no times can satisfy (a negative cycle of the simple temporal network)."""
    from flexrr.acts.network import minimal_network

    if minimal_network(n, constraints) is None:
        raise checker.error(name, f"the temporal constraints of chronicle {name} can never all hold")
