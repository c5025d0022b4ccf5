"""Scripted exogenous events: a JSON list of changes applied to the world after a given step.

``[{"after_step": 2, "set": {"(fuel f1)": 4000}, "change": {"(time-spent)": 600},
"add": ["(road a b)"], "delete": ["(road b c)"]}]`` — ``set`` assigns,
``change`` adds a delta, ``add``/``delete`` make atoms true/false;
``after_step: 0`` means before the first action. Names are checked against
the domain and problem like a state file's.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

from flexrr.errors import InputError
from flexrr.lang import model as m
from flexrr.lang.parse import read_text
from flexrr.task.stateio import Observation, _check_term, finite_number, normalise_term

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


class _NotFinite(ValueError):
    def __init__(self, token: str) -> None:
        super().__init__(token)
        self.token = token


def _refuse_constant(token: str) -> float:
    """``NaN``, ``Infinity`` and ``-Infinity`` are not JSON numbers: refused, as a state file refuses them."""
    raise _NotFinite(token)


def _locate(text: str, needle: str) -> tuple[int, int]:
    offset = text.find(needle)
    if offset < 0:
        return 1, 1
    return text.count("\n", 0, offset) + 1, offset - (text.rfind("\n", 0, offset) + 1) + 1


def parse_events(text: str, path: str, domain: m.Domain, problem: m.Problem) -> tuple[Event, ...]:
    """Parse and check an events document."""
    try:
        data = json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as exc:
        raise InputError(path, exc.lineno, exc.colno, f"invalid JSON: {exc.msg}") from None
    except RecursionError:
        raise InputError(path, 1, 1, "JSON nested too deeply") from None
    except _NotFinite as exc:
        raise InputError(
            path, *_locate(text, exc.token), f"{exc.token} is not a number JSON allows"
        ) from None
    except ValueError:  # an integer with more digits than Python converts
        digits = re.search(r"[0-9]{1000,}", text)
        where = _locate(text, digits.group(0)[:50]) if digits else (1, 1)
        raise InputError(path, *where, "invalid JSON: a number with far too many digits") from None
    if not isinstance(data, list):
        raise InputError(path, 1, 1, 'events are a list of {"after_step": K, "set": {...}, ...} objects')
    objects = {**dict(domain.constants), **dict(problem.objects)}

    def term(raw: object, functions: bool) -> str:
        what = "fluent" if functions else "atom"
        shown = json.dumps(raw)
        if not isinstance(raw, str) or (name := normalise_term(raw)) is None:
            raise InputError(path, *_locate(text, shown), f"{shown} is not a ground {what}")
        wrong = _check_term(domain, objects, name, functions=functions)
        if wrong is not None:
            raise InputError(path, *_locate(text, shown), f"{wrong} in {raw}")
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
                number = finite_number(value)
                if number is None:
                    raise InputError(
                        path, *_locate(text, json.dumps(name)), f"value of {name} must be a finite number"
                    )
                out.append((term(name, True), number))
            return tuple(out)

        def atoms(key: str, entry: dict[str, object] = item) -> tuple[str, ...]:
            raw = entry.get(key, [])
            if not isinstance(raw, list):
                raise InputError(path, *_locate(text, json.dumps(key)), f"'{key}' must be a list of atoms")
            return tuple(term(a, False) for a in raw)

        events.append(Event(step, numbers("set"), numbers("change"), atoms("add"), atoms("delete")))
    return tuple(events)


def read_events(path: str | Path, domain: m.Domain, problem: m.Problem) -> tuple[Event, ...]:
    return parse_events(read_text(path), str(path), domain, problem)
