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
    """The JSON form of ``state``: every true atom and every fluent, static ones included."""
    return {"atoms": task.atom_names(state), "fluents": task.fluent_values(state)}


def observation_of(task: Task, state: State) -> Observation:
    data = state_to_json(task, state)
    return Observation(frozenset(data["atoms"]), dict(data["fluents"]))


def _locate(text: str, needle: str) -> tuple[int, int]:
    offset = text.find(json.dumps(needle))
    if offset < 0:
        return 1, 1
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
    """Parse and check a state document."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(path, exc.lineno, exc.colno, f"invalid JSON: {exc.msg}") from None
    except RecursionError:
        raise InputError(path, 1, 1, "JSON nested too deeply") from None
    if not isinstance(data, dict):
        raise InputError(path, 1, 1, 'a state is an object {"atoms": [...], "fluents": {...}}')
    unknown = set(data) - {"atoms", "fluents"}
    if unknown:
        key = sorted(unknown)[0]
        raise InputError(
            path, *_locate(text, key), f"unknown key '{key}' (a state has 'atoms' and 'fluents')"
        )
    objects = {**dict(domain.constants), **dict(problem.objects)}
    atoms: set[str] = set()
    raw_atoms = data.get("atoms", [])
    if not isinstance(raw_atoms, list):
        raise InputError(path, *_locate(text, "atoms"), "'atoms' must be a list of strings")
    for item in raw_atoms:
        if not isinstance(item, str):
            raise InputError(path, *_locate(text, "atoms"), f"atom {json.dumps(item)} is not a string")
        term = normalise_term(item)
        if term is None:
            raise InputError(
                path, *_locate(text, item), f"'{item}' is not a ground atom like (at plane1 city0)"
            )
        problem_with = _check_term(domain, objects, term, functions=False)
        if problem_with:
            raise InputError(path, *_locate(text, item), f"{item}: {problem_with}")
        atoms.add(term)
    fluents: dict[str, float | None] = {}
    raw_fluents = data.get("fluents", {})
    if not isinstance(raw_fluents, dict):
        raise InputError(path, *_locate(text, "fluents"), "'fluents' must be an object of name: number")
    for key, value in raw_fluents.items():
        term = normalise_term(key)
        if term is None:
            raise InputError(path, *_locate(text, key), f"'{key}' is not a ground fluent like (fuel plane1)")
        problem_with = _check_term(domain, objects, term, functions=True)
        if problem_with:
            raise InputError(path, *_locate(text, key), f"{key}: {problem_with}")
        if value is None:
            fluents[term] = None
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(path, *_locate(text, key), f"value of {key} must be a finite number or null")
        fluents[term] = float(value)
    return Observation(frozenset(atoms), fluents)


def read_observation(path: str | Path, domain: m.Domain, problem: m.Problem) -> Observation:
    """Read a state file (see :func:`parse_observation`)."""
    return parse_observation(read_text(path), str(path), domain, problem)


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
