"""Text to syntax tree: the Lark grammar, a pre-pass for clear errors, and the transformer.

The pre-pass rejects, with a precise location, what a parser generator reports
badly: empty and binary files, unbalanced parentheses, expressions nested so
deeply that a recursive transformer would overflow, and numbers that do not
parse. Lark (LALR) then parses the lower-cased text and the transformer builds
the nodes of :mod:`flexrr.lang.syntax`. Nothing read is ever evaluated.
"""

from __future__ import annotations

import math
import os
import re
import string
from collections.abc import Iterable
from functools import lru_cache
from pathlib import Path
from typing import Any

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import (
    UnexpectedCharacters,
    UnexpectedEOF,
    UnexpectedInput,
    UnexpectedToken,
    VisitError,
)

from flexrr.deadline import OutOfTime, held_alarm
from flexrr.errors import InputError
from flexrr.lang import syntax as s

MAX_DEPTH = 200
MAX_BYTES = 64 * 1024 * 1024

_WORD = re.compile(r"[^\s()\[\]{};,]+")
_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")
_LOOKS_NUMERIC = re.compile(r"[+-]?\.?\d")
# Only ASCII letters are folded: str.lower() may change the length of other
# characters and so shift every position Lark reports after them.
_ASCII_LOWER = str.maketrans(string.ascii_uppercase, string.ascii_lowercase)


def _cache_file(grammar: str) -> str | bool:
    """Where Lark keeps the built parser tables between processes: a folder only this user may write.

    The file is named by a hash of the grammar, Lark's version and Python's, so that
    checkouts with different grammars (or interpreters) keep a file each instead of
    rebuilding over one another's (Lark checks its own hash inside too, and rebuilds on a
    mismatch); without a private folder (no home, read-only), the tables are built in
    every process.
    """
    import hashlib
    import sys

    import lark

    folder = Path.home() / ".cache" / "flexrr"
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        info = folder.stat()
    except (OSError, RuntimeError):
        return False
    if info.st_uid != os.getuid() or info.st_mode & 0o022:
        return False
    key = f"{grammar}\0{lark.__version__}\0{sys.version_info[:2]}".encode()
    return str(folder / f"grammar-lalr-{hashlib.sha256(key).hexdigest()[:16]}.cache")


@lru_cache(maxsize=1)
def _parser() -> Lark:
    """The one parser of the grammar: files from ``start``, a lone expression (flexrr.lang.expression) from ``f_exp``."""
    grammar = (Path(__file__).resolve().parent / "grammar.lark").read_text(encoding="utf-8")
    with held_alarm():  # a budget's alarm must not ring inside: Lark would rebuild its tables (~1 s)
        return Lark(
            grammar,
            parser="lalr",
            start=["start", "f_exp"],
            propagate_positions=True,
            maybe_placeholders=False,
            cache=_cache_file(grammar),
        )


def read_text(path: str | Path, kind: str = "PDDL text") -> str:
    """Read a source file as text, rejecting missing, empty and binary files.

    ``kind`` names what the file should hold, for the messages. A UTF-8 byte
    order mark is dropped.
    """
    name = str(path)
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(name, 1, 1, "no such file") from None
    except IsADirectoryError:
        raise InputError(name, 1, 1, "is a directory, not a file") from None
    except OSError as exc:
        raise InputError(name, 1, 1, f"cannot read file: {exc.strerror}") from None
    if len(data) > MAX_BYTES:
        raise InputError(name, 1, 1, f"file is larger than {MAX_BYTES // (1024 * 1024)} MiB")
    if b"\x00" in data:
        nul = data.index(b"\x00")
        line = data.count(b"\n", 0, nul) + 1
        raise InputError(
            name, line, _char_column(data, nul), f"binary file (contains NUL bytes), expected {kind}"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        byte = data[exc.start]
        raise InputError(
            name, line, _char_column(data, exc.start), f"not UTF-8 text (byte 0x{byte:02x}), expected {kind}"
        ) from None
    if text.startswith("\ufeff"):
        text = text[1:]
    if not text.strip():
        raise InputError(name, 1, 1, "empty file")
    return text


def _char_column(data: bytes, offset: int) -> int:
    """The 1-based column, in characters, of byte ``offset`` (the bytes before it on its line decode)."""
    start = data.rfind(b"\n", 0, offset) + 1
    before = data[start:offset].decode("utf-8", errors="replace")
    if start == 0 and before.startswith("\ufeff"):
        before = before[1:]
    return len(before) + 1


def _position(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return line, column


def precheck(text: str, path: str) -> None:
    """Check parentheses, nesting depth and number syntax before parsing.

    Sections such as ``(:predicates`` only ever open directly inside the
    ``(define ...)``: when one opens deeper, the paren left open before it is
    the one that is never closed, and that is where the error is reported
    (rather than at the ``(define`` that ends up unclosed). When the
    definition is closed and more text follows, a ``)`` too many came before.
    """
    stack: list[int] = []
    suspect: int | None = None  # the '(' left open when a section opened too deep
    closed_at: int | None = None  # the ')' that closed the top-level form
    first_open = 0
    content = False
    i = 0
    n = len(text)
    while i < n:
        ch = text[i]
        if ch == ";":
            nl = text.find("\n", i)
            i = n if nl < 0 else nl
            continue
        if closed_at is not None and ch == "(":
            line, column = _position(text, first_open)
            raise InputError(
                path,
                *_position(text, closed_at),
                f"unbalanced parentheses: this ')' closes the definition opened at {line}:{column}, "
                "but more follows (one ')' too many before here?)",
            )
        if closed_at is not None and not ch.isspace() and ch != ")":
            junk = _WORD.match(text, i)
            shown = junk.group(0) if junk else ch
            raise InputError(
                path, *_position(text, i), f"unexpected '{shown}' after the end of the definition"
            )
        if not ch.isspace():
            content = True
        if ch == "(":
            if suspect is None and len(stack) >= 2 and text.startswith(":", i + 1):
                suspect = stack[-1]
            if not stack:
                first_open = i
            stack.append(i)
            if len(stack) > MAX_DEPTH:
                raise InputError(path, *_position(text, i), f"nested more than {MAX_DEPTH} levels deep")
        elif ch == ")":
            if not stack:
                raise InputError(path, *_position(text, i), "unbalanced parentheses: ')' closes nothing")
            stack.pop()
            if not stack:
                closed_at = i
        elif not ch.isspace():
            match = _WORD.match(text, i)
            if match:
                word = match.group(0)
                if _LOOKS_NUMERIC.match(word):
                    if not _NUMBER.fullmatch(word):
                        raise InputError(path, *_position(text, i), f"'{word}' is not a number")
                    if not math.isfinite(float(word)):
                        raise InputError(path, *_position(text, i), f"number '{word}' is out of range")
                i = match.end()
                continue
        i += 1
    if stack:
        where = suspect if suspect is not None else stack[-1]
        raise InputError(path, *_position(text, where), "unbalanced parentheses: '(' is never closed")
    if not content:
        raise InputError(path, 1, 1, "empty file (nothing but comments)")


_FRIENDLY = {
    "NAME": "a name",
    "VARIABLE": "a ?variable",
    "NUMBER": "a number",
    "MODALITY_LABEL": "a modality label (name:)",
    "REQUIREMENT": "a :requirement",
    "COMPARE": "a comparison (< <= = >= >)",
    "ARITH": "an operator (+ * /)",
    "ASSIGN_OP": "an assignment (assign increase decrease scale-up scale-down)",
    "OPTIMISATION": "minimize or maximize",
}


def _describe_expected(parser: Lark, names: Iterable[str]) -> str:
    patterns = {t.name: t.pattern for t in parser.terminals}
    shown: list[str] = []
    for name in sorted(names):
        if name in _FRIENDLY:
            shown.append(_FRIENDLY[name])
        elif name in patterns and patterns[name].type == "str":
            shown.append(f"'{patterns[name].value}'")
        elif name == "$END":
            shown.append("end of file")
        else:
            shown.append(name.lower())
    unique = sorted(set(shown))
    if len(unique) > 8:
        unique = [*unique[:8], "..."]
    return ", ".join(unique)


# PDDL constructs beyond PDDL 2.1 level 2 that the grammar does not know: a
# parse error right after one of them is reported as "not supported" there.
_UNSUPPORTED = {
    "preference": "preferences",
}
_UNSUPPORTED_SECTIONS = {
    ":durative-action": "durative actions (':durative-action')",
    ":derived": "derived predicates (':derived')",
    ":constraints": "constraints (':constraints')",
}
_TIMED = "timed conditions and effects ('at start', 'at end')"
_OPENING_WORD = re.compile(r"\(\s*([^\s()]+)(?:\s+([^\s()]+))?\s*$")


def _unsupported(text: str, token: Token, path: str) -> InputError | None:
    """A clear message when the parse failed just after a construct flexrr does not support."""
    word = str(token)
    if word in _UNSUPPORTED_SECTIONS:
        return InputError(
            path,
            token.line or 1,
            token.column or 1,
            f"{_UNSUPPORTED_SECTIONS[word]} are not supported (PDDL 2.1 level 2 with modalities)",
        )
    start = token.start_pos if token.start_pos is not None else 0
    before = _OPENING_WORD.search(text, max(0, start - 200), start)
    if before is None:
        return None
    first, second = before.group(1).lower(), (before.group(2) or "").lower()
    what = _UNSUPPORTED.get(first) if not second else None
    if first == "at" and second in ("start", "end"):
        what = _TIMED
    if what is not None:
        return InputError(
            path,
            *_position(text, before.start()),
            f"{what} are not supported (PDDL 2.1 level 2 with modalities)",
        )
    return None


def _syntax_error(parser: Lark, exc: UnexpectedInput, path: str, text: str) -> InputError:
    if isinstance(exc, UnexpectedToken):
        token = exc.token
        if token.type == "$END":
            line, column = _position(text, len(text))
            return InputError(path, line, column, "unexpected end of file")
        unsupported = _unsupported(text, token, path)
        if unsupported is not None:
            return unsupported
        expected = _describe_expected(parser, exc.accepts or exc.expected)
        shown = str(token)
        return InputError(
            path, token.line or 1, token.column or 1, f"unexpected '{shown}'; expected {expected}"
        )
    if isinstance(exc, UnexpectedCharacters):
        offset = exc.pos_in_stream or 0
        char = text[offset] if offset < len(text) else "?"
        return InputError(path, exc.line, exc.column, f"unexpected character '{char}'")
    if isinstance(exc, UnexpectedEOF):
        line, column = _position(text, len(text))
        return InputError(path, line, column, "unexpected end of file")
    return InputError(path, getattr(exc, "line", 1), getattr(exc, "column", 1), str(exc))


def parse_text(text: str, path: str = "<string>") -> s.SDomain | s.SProblem:
    """Parse a PDDL domain or problem from ``text``; ``path`` names it in errors."""
    precheck(text, path)
    parser = _parser()
    try:
        tree = parser.parse(text.translate(_ASCII_LOWER), start="start")
    except UnexpectedInput as exc:
        raise _syntax_error(parser, exc, path, text) from None
    try:
        node = _Builder(path).transform(tree)
    except VisitError as exc:  # the builder's own located errors come back wrapped, and a deadline passing
        if isinstance(exc.orig_exc, (InputError, OutOfTime)):
            raise exc.orig_exc from None
        raise
    assert isinstance(node, (s.SDomain, s.SProblem))
    return node


def section_position(path: str | Path, keyword: str) -> tuple[int, int]:
    """Where ``(:keyword`` opens in a PDDL file (outside comments); 1:1 when it cannot be found."""
    try:
        text = read_text(path)
    except InputError:
        return 1, 1
    blanked = re.sub(r";[^\n]*", lambda c: " " * len(c.group(0)), text)
    match = re.search(r"\(\s*:" + re.escape(keyword) + r"(?![a-z0-9_\-])", blanked, re.IGNORECASE)
    return _position(text, match.start()) if match else (1, 1)


def parse_file(path: str | Path) -> s.SDomain | s.SProblem:
    """Parse a PDDL domain or problem file."""
    return parse_text(read_text(path), str(path))


def _pos(item: Any) -> s.Pos:
    if isinstance(item, Token):
        return s.Pos(item.line or 1, item.column or 1)
    meta = getattr(item, "meta", item)
    if getattr(meta, "empty", True):
        return s.Pos(1, 1)
    return s.Pos(meta.line, meta.column)


def _quantified(children: list[Any]) -> tuple[tuple[s.STyped, ...], Any]:
    """The variables and the body of a ``forall``/``exists`` (no variables: ``typed_vars`` is absent)."""
    if len(children) == 1:
        return (), children[0]
    return children[0], children[1]


def _term(token: Token) -> s.STerm:
    return s.STerm(str(token), _pos(token))


@v_args(meta=True)
class _Builder(Transformer[Token, Any]):
    """Build syntax nodes from the Lark tree; one small method per grammar rule."""

    def __init__(self, path: str) -> None:
        super().__init__()
        self.path = path

    # -- shared pieces
    def start(self, meta: Any, children: list[Any]) -> Any:
        return children[0]

    def names(self, meta: Any, children: list[Token]) -> list[Token]:
        return children

    vars = names

    def type(self, meta: Any, children: list[Token]) -> tuple[str, ...]:
        return (str(children[0]),)

    def either_type(self, meta: Any, children: list[Token]) -> tuple[str, ...]:
        return tuple(str(c) for c in children)

    def typed_names(self, meta: Any, children: list[Any]) -> tuple[s.STyped, ...]:
        out: list[s.STyped] = []
        pending: list[Token] = []
        for child in children:
            if isinstance(child, list):
                pending = child
                out.extend(s.STyped(str(t), (), _pos(t)) for t in pending)
            else:  # a type closes the names just before it
                for k in range(len(out) - len(pending), len(out)):
                    out[k] = s.STyped(out[k].name, child, out[k].pos)
                pending = []
        return tuple(out)

    typed_vars = typed_names

    def skeleton(self, meta: Any, children: list[Any]) -> s.SSkeleton:
        name, params = children
        return s.SSkeleton(str(name), params, _pos(name))

    def function_decl(self, meta: Any, children: list[Any]) -> s.SSkeleton:
        skeleton: s.SSkeleton = children[0]
        if len(children) > 1 and str(children[1]) != "number":
            tok = children[1]
            raise InputError(self.path, tok.line, tok.column, f"function type must be 'number', not '{tok}'")
        return skeleton

    # -- domain
    def requirements(self, meta: Any, children: list[Token]) -> tuple[str, Any]:
        return ("requirements", tuple((str(t), _pos(t)) for t in children))

    def types(self, meta: Any, children: list[Any]) -> tuple[str, Any]:
        return ("types", children[0])

    def constants(self, meta: Any, children: list[Any]) -> tuple[str, Any]:
        return ("constants", children[0])

    def predicates(self, meta: Any, children: list[Any]) -> tuple[str, Any]:
        return ("predicates", tuple(children))

    def functions(self, meta: Any, children: list[Any]) -> tuple[str, Any]:
        return ("functions", tuple(children))

    def domain(self, meta: Any, children: list[Any]) -> s.SDomain:
        name = children[0]
        parts: dict[str, Any] = {}
        sections: list[tuple[str, s.Pos]] = []
        actions: list[s.SAction] = []
        for child in children[1:]:
            if isinstance(child, s.SAction):
                actions.append(child)
                continue
            key, value = child
            sections.append((key, s.Pos(meta.line, meta.column)))
            if key in parts:
                parts[key] = parts[key] + value
            else:
                parts[key] = value
        return s.SDomain(
            name=str(name),
            requirements=parts.get("requirements", ()),
            types=parts.get("types", ()),
            constants=parts.get("constants", ()),
            predicates=parts.get("predicates", ()),
            functions=parts.get("functions", ()),
            actions=tuple(actions),
            sections=tuple(sections),
            pos=_pos(meta),
        )

    # -- actions
    def action(self, meta: Any, children: list[Any]) -> s.SAction:
        name = children[0]
        return s.SAction(str(name), tuple(children[1:]), _pos(name))

    def parameters(self, meta: Any, children: list[Any]) -> s.SField:
        return s.SParametersField("parameters", _pos(meta), children[0] if children else ())

    def precondition(self, meta: Any, children: list[Any]) -> s.SField:
        return s.SCondField("precondition", _pos(meta), children[0])

    def effect(self, meta: Any, children: list[Any]) -> s.SField:
        return s.SEffField("effect", _pos(meta), children[0])

    def canonical_modalities(self, meta: Any, children: list[Any]) -> s.SField:
        return s.SModalitiesField("modalities", _pos(meta), tuple(children))

    def inline_modalities(self, meta: Any, children: list[Any]) -> s.SField:
        return s.SModalityNamesField("modality-names", _pos(meta), children[0])

    def modality_names(self, meta: Any, children: list[Token]) -> tuple[tuple[str, s.Pos], ...]:
        return tuple((str(t), _pos(t)) for t in children)

    def modality_def(self, meta: Any, children: list[Any]) -> s.SModalityDef:
        name = children[0]
        pre: s.SCond | None = None
        eff: s.SEff | None = None
        for field in children[1:]:
            if field.keyword == "precondition":
                if pre is not None:
                    raise InputError(
                        self.path, field.pos.line, field.pos.column, "second :precondition in modality"
                    )
                pre = field.value
            else:
                if eff is not None:
                    raise InputError(
                        self.path, field.pos.line, field.pos.column, "second :effect in modality"
                    )
                eff = field.value
        return s.SModalityDef(str(name), pre, eff, _pos(name))

    def num_precondition(self, meta: Any, children: list[Any]) -> s.SField:
        return s.SCondsField("numprecondition", _pos(meta), tuple(children))

    def num_effect(self, meta: Any, children: list[Any]) -> s.SField:
        return s.SEffsField("numeffect", _pos(meta), tuple(children))

    def over_all_condition(self, meta: Any, children: list[Any]) -> s.SField:
        return s.SCondsField("condition", _pos(meta), children[0])

    def over_all(self, meta: Any, children: list[Any]) -> tuple[s.SCond, ...]:
        return (children[0],)

    def over_all_and(self, meta: Any, children: list[Any]) -> tuple[s.SCond, ...]:
        return tuple(c for group in children for c in group)

    # -- conditions
    def atom(self, meta: Any, children: list[Token]) -> s.SAtom:
        return s.SAtom(str(children[0]), tuple(_term(t) for t in children[1:]), _pos(meta))

    def and_gd(self, meta: Any, children: list[Any]) -> s.SAnd:
        return s.SAnd(tuple(children), _pos(meta))

    def empty_gd(self, meta: Any, children: list[Any]) -> s.SAnd:
        return s.SAnd((), _pos(meta))

    def not_gd(self, meta: Any, children: list[Any]) -> s.SNot:
        return s.SNot(children[0], _pos(meta))

    def or_gd(self, meta: Any, children: list[Any]) -> s.SOr:
        return s.SOr(tuple(children), _pos(meta))

    def imply_gd(self, meta: Any, children: list[Any]) -> s.SImply:
        return s.SImply(children[0], children[1], _pos(meta))

    def exists_gd(self, meta: Any, children: list[Any]) -> s.SQuantified:
        return s.SQuantified(False, *_quantified(children), _pos(meta))

    def forall_gd(self, meta: Any, children: list[Any]) -> s.SQuantified:
        return s.SQuantified(True, *_quantified(children), _pos(meta))

    def comparison(self, meta: Any, children: list[Any]) -> s.SCompare:
        op, lhs, rhs = children
        return s.SCompare(str(op), lhs, rhs, _pos(meta))

    def modality_gd(self, meta: Any, children: list[Any]) -> s.SModalityCond:
        return s.SModalityCond(str(children[0])[:-1], tuple(children[1:]), _pos(meta))

    # -- effects
    def and_eff(self, meta: Any, children: list[Any]) -> s.SAndEff:
        return s.SAndEff(tuple(children), _pos(meta))

    def empty_eff(self, meta: Any, children: list[Any]) -> s.SAndEff:
        return s.SAndEff((), _pos(meta))

    def add_eff(self, meta: Any, children: list[Any]) -> s.SAdd:
        return s.SAdd(children[0], _pos(meta))

    def del_eff(self, meta: Any, children: list[Any]) -> s.SDel:
        return s.SDel(children[0], _pos(meta))

    def num_eff(self, meta: Any, children: list[Any]) -> s.SNumEff:
        op, fluent, expr = children
        return s.SNumEff(str(op), fluent, expr, _pos(meta))

    def modality_eff(self, meta: Any, children: list[Any]) -> s.SModalityEff:
        return s.SModalityEff(str(children[0])[:-1], tuple(children[1:]), _pos(meta))

    def when_eff(self, meta: Any, children: list[Any]) -> s.SWhen:
        return s.SWhen(children[0], children[1], _pos(meta))

    def forall_eff(self, meta: Any, children: list[Any]) -> s.SForallEff:
        params, effect = _quantified(children)
        return s.SForallEff(params, effect, _pos(meta))

    # -- expressions
    def number(self, meta: Any, children: list[Token]) -> s.SNumber:
        return s.SNumber(float(children[0]), _pos(children[0]))

    def arith(self, meta: Any, children: list[Any]) -> s.SArith:
        return s.SArith(str(children[0]), tuple(children[1:]), _pos(meta))

    def minus(self, meta: Any, children: list[Any]) -> s.SArith:
        return s.SArith("-", tuple(children), _pos(meta))

    def f_head(self, meta: Any, children: list[Token]) -> s.SFluent:
        return s.SFluent(str(children[0]), tuple(_term(t) for t in children[1:]), _pos(meta))

    def bare_function(self, meta: Any, children: list[Token]) -> s.SFluent:
        return s.SFluent(str(children[0]), (), _pos(children[0]), bare=True)

    def bare_variable(self, meta: Any, children: list[Token]) -> s.SVarExpr:
        return s.SVarExpr(_term(children[0]), _pos(children[0]))

    # -- problem
    def objects(self, meta: Any, children: list[Any]) -> tuple[str, Any]:
        return ("objects", children[0])

    def init(self, meta: Any, children: list[Any]) -> tuple[str, Any]:
        return ("init", tuple(children))

    def ground_atom(self, meta: Any, children: list[Token]) -> s.SAtom:
        return s.SAtom(str(children[0]), tuple(_term(t) for t in children[1:]), _pos(meta))

    def init_value(self, meta: Any, children: list[Any]) -> tuple[s.SFluent, s.SNumber]:
        fluent, number = children
        return (fluent, s.SNumber(float(number), _pos(number)))

    def goal(self, meta: Any, children: list[Any]) -> tuple[str, Any]:
        return ("goal", children[0])

    def metric(self, meta: Any, children: list[Any]) -> tuple[str, Any]:
        return ("metric", (str(children[0]), children[1], _pos(meta)))

    def problem(self, meta: Any, children: list[Any]) -> s.SProblem:
        name, domain_name = children[0], children[1]
        parts: dict[str, Any] = {}
        sections: list[tuple[str, s.Pos]] = []
        for key, value in children[2:]:
            if key in parts and key in ("goal", "metric"):
                at = value.pos if key == "goal" else value[2]
                raise InputError(self.path, at.line, at.column, f"the problem has a second :{key} section")
            sections.append((key, _pos(meta)))
            parts[key] = parts[key] + value if key in parts else value
        init = parts.get("init", ())
        return s.SProblem(
            name=str(name),
            domain_name=str(domain_name),
            domain_pos=_pos(domain_name),
            requirements=parts.get("requirements", ()),
            objects=parts.get("objects", ()),
            init_atoms=tuple(i for i in init if isinstance(i, s.SAtom)),
            init_values=tuple(i for i in init if isinstance(i, tuple)),
            goal=parts.get("goal"),
            metric=parts.get("metric"),
            sections=tuple(sections),
            pos=_pos(meta),
        )
