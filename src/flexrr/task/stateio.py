"""States as JSON: ``{"atoms": ["(at plane1 city0)", ...], "fluents": {"(fuel plane1)": 1053.0}}``.

Ground terms are lower case with single spaces. A state file is a full
observation: atoms not listed are false, fluents not listed (or ``null``)
are undefined. Reading checks every name against the domain and problem and
reports errors as ``file:line:column``.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from flexrr.errors import InputError
from flexrr.lang import model as m
from flexrr.lang.parse import read_text
from flexrr.task.task import State, Task

_TERM = re.compile(r"\(\s*([a-z][a-z0-9_\-]*)((?:\s+[a-z][a-z0-9_\-]*)*)\s*\)")


@dataclass(frozen=True, slots=True)
class Observation:
    """A full state by names, not yet bound to a task's ids."""

    atoms: frozenset[str]
    fluents: dict[str, float | None]


def state_to_json(task: Task, state: State) -> dict[str, Any]:
    """The JSON form of ``state``: every true atom and every fluent, static ones included.

    A value past the floats (an effect that overflowed) is written ``null``, as an undefined one:
    JSON has no infinity.
    """
    fluents = {k: v if v is None or math.isfinite(v) else None for k, v in task.fluent_values(state).items()}
    return {"atoms": task.atom_names(state), "fluents": fluents}


def observation_of(task: Task, state: State) -> Observation:
    data = state_to_json(task, state)
    return Observation(frozenset(data["atoms"]), dict(data["fluents"]))


_JSON_WS = re.compile(r"[ \t\n\r]*")
_DECODER = json.JSONDecoder()
_LONG_DIGITS = re.compile(r"\d{1000,}")


@dataclass
class _Entry:
    """A value of the state document with the offset where it is written (and its key's)."""

    value: Any
    offset: int
    key: str = ""
    key_offset: int = 0


def _too_deep(text: str, limit: int = 500) -> int:
    """The offset of the first bracket nested more than ``limit`` deep (0 when there is none)."""
    depth = 0
    in_string = escaped = False
    for i, ch in enumerate(text):
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > limit:
                return i
        elif ch in "]}":
            depth -= 1
    return 0


def finite_number(value: object) -> float | None:
    """``value`` as a finite float, or None when it is not a number (a boolean is not) or out of range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None


def _text(text: str) -> str:
    """``text`` as written, or JSON-escaped when it holds line breaks or other control characters."""
    return text if text.isprintable() else json.dumps(text)


def _shorten(text: str, width: int = 40) -> str:
    return text if len(text) <= width else text[: width - 3] + "..."


def _skip(text: str, i: int) -> int:
    match = _JSON_WS.match(text, i)
    return match.end() if match else i


def _scan_object(text: str, i: int) -> tuple[list[_Entry], int]:
    """Entries of the JSON object at ``i`` (duplicates kept, in order) and the offset after it."""
    out: list[_Entry] = []
    i = _skip(text, i + 1)
    if text[i] == "}":
        return out, i + 1
    while True:
        key_offset = i
        key, i = _DECODER.raw_decode(text, i)
        i = _skip(text, _skip(text, i) + 1)  # the ':'
        value, end = _DECODER.raw_decode(text, i)
        out.append(_Entry(value, i, key, key_offset))
        i = _skip(text, end)
        if text[i] != ",":
            return out, i + 1
        i = _skip(text, i + 1)


def _scan_list(text: str, i: int) -> list[_Entry]:
    out: list[_Entry] = []
    i = _skip(text, i + 1)
    if text[i] == "]":
        return out
    while True:
        value, end = _DECODER.raw_decode(text, i)
        out.append(_Entry(value, i))
        i = _skip(text, end)
        if text[i] != ",":
            return out
        i = _skip(text, i + 1)


def _position(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def normalise_term(text: str) -> str | None:
    """``( At  Plane1 city0 )`` → ``(at plane1 city0)``; None when it is not a ground term."""
    match = _TERM.fullmatch(text.strip().lower())
    if not match:
        return None
    args = match.group(2).split()
    return f"({' '.join([match.group(1), *args])})"


def _check_term(domain: m.Domain, objects: dict[str, str], term: str, functions: bool) -> str | None:
    """Why ``term`` is not a ground atom (or fluent) of the domain; None when it is."""
    parts = term[1:-1].split()
    table = domain.functions if functions else domain.predicates
    what = "function" if functions else "predicate"
    sig = next((s for s in table if s.name == parts[0]), None)
    if sig is None:
        return f"unknown {what} '{parts[0]}'"
    args = parts[1:]
    if len(args) != sig.arity:
        return f"{what} '{sig.name}' takes {sig.arity} argument(s), got {len(args)}"
    for arg, param in zip(args, sig.parameters, strict=True):
        if arg not in objects:
            return f"unknown object '{arg}'"
        if not any(domain.is_subtype(objects[arg], t) for t in param.types):
            return f"object '{arg}' has type {objects[arg]}, expected {' or '.join(param.types)}"
    return None


def parse_observation(text: str, path: str, domain: m.Domain, problem: m.Problem) -> Observation:
    """Parse and check a state document; every error is located at the value (or key) at fault."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(path, exc.lineno, exc.colno, f"invalid JSON: {exc.msg}") from None
    except RecursionError:
        raise InputError(path, *_position(text, _too_deep(text)), "JSON nested too deeply") from None
    except ValueError:  # an integer with more digits than Python converts
        digits = _LONG_DIGITS.search(text)
        line, column = _position(text, digits.start()) if digits else (1, 1)
        raise InputError(path, line, column, "invalid JSON: a number with far too many digits") from None

    def error(offset: int, message: str) -> InputError:
        return InputError(path, *_position(text, offset), message)

    start = _skip(text, 0)
    if not isinstance(data, dict):
        raise error(start, 'a state is an object {"atoms": [...], "fluents": {...}}')
    top, _ = _scan_object(text, start)
    seen: dict[str, int] = {}
    for entry in top:
        if entry.key not in ("atoms", "fluents"):
            raise error(
                entry.key_offset, f"unknown key '{_text(entry.key)}' (a state has 'atoms' and 'fluents')"
            )
        if entry.key in seen:
            line, column = _position(text, seen[entry.key])
            raise error(entry.key_offset, f"key '{entry.key}' is given twice (first at {line}:{column})")
        seen[entry.key] = entry.key_offset
    parts = {entry.key: entry for entry in top}
    objects = {**dict(domain.constants), **dict(problem.objects)}

    atoms: set[str] = set()
    if "atoms" in parts:
        raw_atoms = parts["atoms"]
        if not isinstance(raw_atoms.value, list):
            raise error(raw_atoms.offset, "'atoms' must be a list of strings like \"(at plane1 city0)\"")
        for item in _scan_list(text, raw_atoms.offset):
            if not isinstance(item.value, str):
                raise error(item.offset, f"atom {_shorten(json.dumps(item.value))} is not a string")
            term = normalise_term(item.value)
            if term is None:
                raise error(item.offset, f"'{_text(item.value)}' is not a ground atom like (at plane1 city0)")
            problem_with = _check_term(domain, objects, term, functions=False)
            if problem_with:
                raise error(item.offset, f"{_text(item.value)}: {problem_with}")
            atoms.add(term)

    fluents: dict[str, float | None] = {}
    if "fluents" in parts:
        raw_fluents = parts["fluents"]
        if not isinstance(raw_fluents.value, dict):
            raise error(raw_fluents.offset, "'fluents' must be an object of name: number")
        first: dict[str, int] = {}
        for entry in _scan_object(text, raw_fluents.offset)[0]:
            key, value = entry.key, entry.value
            term = normalise_term(key)
            if term is None:
                raise error(entry.key_offset, f"'{_text(key)}' is not a ground fluent like (fuel plane1)")
            problem_with = _check_term(domain, objects, term, functions=True)
            if problem_with:
                raise error(entry.key_offset, f"{_text(key)}: {problem_with}")
            if term in first:
                line, column = _position(text, first[term])
                raise error(entry.key_offset, f"fluent {term} is given twice (first at {line}:{column})")
            first[term] = entry.key_offset
            if value is None:
                fluents[term] = None
                continue
            number = finite_number(value)
            if number is None:
                big = isinstance(value, int) and not isinstance(value, bool)
                shown = "a number out of range" if big else _shorten(json.dumps(value))
                raise error(
                    entry.offset, f"value of {_text(key)} must be a finite number or null, not {shown}"
                )
            fluents[term] = number
    return Observation(frozenset(atoms), fluents)


def read_observation(path: str | Path, domain: m.Domain, problem: m.Problem) -> Observation:
    """Read a state file (see :func:`parse_observation`)."""
    return parse_observation(read_text(path, "a JSON state"), str(path), domain, problem)


def _term_parts(term: str) -> tuple[str, tuple[m.Term, ...]]:
    parts = term[1:-1].split()
    return parts[0], tuple(m.Term(a) for a in parts[1:])


def problem_from_observation(problem: m.Problem, obs: Observation) -> m.Problem:
    """``problem`` with its initial state replaced by the observation (grounding from it)."""
    atoms = tuple(m.Atom(*_term_parts(a)) for a in sorted(obs.atoms))
    values = tuple(
        (m.FluentTerm(*_term_parts(f)), v) for f, v in sorted(obs.fluents.items()) if v is not None
    )
    return replace(problem, init_atoms=atoms, init_values=values)


def _or_nan(value: float | None) -> float:
    return math.nan if value is None else value


def state_from_observation(task: Task, obs: Observation) -> State | None:
    """Bind an observation to ``task``'s ids; None when it changes what the task took as static or unknown."""
    if frozenset(a for a in obs.atoms if a not in task.atom_ids) != task.static_atoms:
        return None
    for name, value in task.static_values.items():
        if obs.fluents.get(name) != value:
            return None
    for name, observed in obs.fluents.items():
        if name not in task.fluent_ids and name not in task.static_values and observed is not None:
            return None
    values = tuple(_or_nan(obs.fluents.get(name)) for name in task.fluents)
    return State(frozenset(task.atom_ids[a] for a in obs.atoms if a in task.atom_ids), values)
