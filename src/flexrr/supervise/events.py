"""Scripted exogenous events: a JSON list of changes applied to the world after a given step.

``[{"after_step": 2, "set": {"(fuel f1)": 4000}, "change": {"(time-spent)": 600},
"add": ["(road a b)"], "delete": ["(road b c)"]}]`` — ``set`` assigns,
``change`` adds a delta, ``add``/``delete`` make atoms true/false;
``after_step: 0`` means before the first action. Names are checked against
the domain and problem like a state file's.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from flexrr.errors import InputError
from flexrr.lang import model as m
from flexrr.lang.parse import read_text
from flexrr.task.stateio import Observation, normalise_term

_KEYS = {"after_step", "set", "change", "add", "delete"}


@dataclass(frozen=True, slots=True)
class Event:
    after_step: int
    set: tuple[tuple[str, float], ...] = ()
    change: tuple[tuple[str, float], ...] = ()
    add: tuple[str, ...] = ()
    delete: tuple[str, ...] = ()

    def apply(self, obs: Observation) -> Observation:
        atoms = (set(obs.atoms) | set(self.add)) - set(self.delete)
        fluents = dict(obs.fluents)
        for name, value in self.set:
            fluents[name] = value
        for name, delta in self.change:
            current = fluents.get(name)
            fluents[name] = None if current is None else current + delta
        return Observation(frozenset(atoms), fluents)


def _locate(text: str, needle: str) -> tuple[int, int]:
    offset = text.find(needle)
    if offset < 0:
        return 1, 1
    return text.count("\n", 0, offset) + 1, offset - (text.rfind("\n", 0, offset) + 1) + 1


def parse_events(text: str, path: str, domain: m.Domain, problem: m.Problem) -> tuple[Event, ...]:
    """Parse and check an events document."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(path, exc.lineno, exc.colno, f"invalid JSON: {exc.msg}") from None
    except RecursionError:
        raise InputError(path, 1, 1, "JSON nested too deeply") from None
    if not isinstance(data, list):
        raise InputError(path, 1, 1, 'events are a list of {"after_step": K, "set": {...}, ...} objects')
    functions = {f.name: f.arity for f in domain.functions}
    predicates = {p.name: p.arity for p in domain.predicates}
    objects = {o for o, _ in (*domain.constants, *problem.objects)}

    def term(raw: object, table: dict[str, int], what: str) -> str:
        if not isinstance(raw, str) or (name := normalise_term(raw)) is None:
            raise InputError(
                path, *_locate(text, json.dumps(raw)), f"{json.dumps(raw)} is not a ground {what}"
            )
        parts = name[1:-1].split()
        if parts[0] not in table:
            raise InputError(path, *_locate(text, json.dumps(raw)), f"unknown {what} '{parts[0]}' in {raw}")
        if table[parts[0]] != len(parts) - 1:
            raise InputError(
                path,
                *_locate(text, json.dumps(raw)),
                f"{what} '{parts[0]}' takes {table[parts[0]]} argument(s) in {raw}",
            )
        for arg in parts[1:]:
            if arg not in objects:
                raise InputError(path, *_locate(text, json.dumps(raw)), f"unknown object '{arg}' in {raw}")
        return name

    events: list[Event] = []
    for item in data:
        if not isinstance(item, dict):
            raise InputError(path, *_locate(text, "{"), "every event is an object")
        unknown = set(item) - _KEYS
        if unknown:
            key = sorted(unknown)[0]
            raise InputError(
                path,
                *_locate(text, json.dumps(key)),
                f"unknown key '{key}' (known: {', '.join(sorted(_KEYS))})",
            )
        step = item.get("after_step")
        if not isinstance(step, int) or isinstance(step, bool) or step < 0:
            raise InputError(
                path, *_locate(text, '"after_step"'), "after_step must be a non-negative integer"
            )

        def numbers(key: str, entry: dict[str, object] = item) -> tuple[tuple[str, float], ...]:
            raw = entry.get(key, {})
            if not isinstance(raw, dict):
                raise InputError(
                    path, *_locate(text, json.dumps(key)), f"'{key}' must map fluents to numbers"
                )
            out = []
            for name, value in raw.items():
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise InputError(
                        path, *_locate(text, json.dumps(name)), f"value of {name} must be a number"
                    )
                out.append((term(name, functions, "fluent"), float(value)))
            return tuple(out)

        def atoms(key: str, entry: dict[str, object] = item) -> tuple[str, ...]:
            raw = entry.get(key, [])
            if not isinstance(raw, list):
                raise InputError(path, *_locate(text, json.dumps(key)), f"'{key}' must be a list of atoms")
            return tuple(term(a, predicates, "atom") for a in raw)

        events.append(Event(step, numbers("set"), numbers("change"), atoms("add"), atoms("delete")))
    return tuple(events)


def read_events(path: str | Path, domain: m.Domain, problem: m.Problem) -> tuple[Event, ...]:
    return parse_events(read_text(path), str(path), domain, problem)
