"""Plan files: one step per line, ``(drive r1 a b) @cruise``.

``;`` starts a comment; an IPC-style ``0:`` or ``0.000:`` prefix and a
trailing ``[duration]`` are accepted and ignored; the ``@modality`` suffix is
optional where the action has one modality or the name is a flattened one
(the binder decides, see :mod:`flexrr.task.plan`). Names are case-insensitive.
"""

from __future__ import annotations

import re
import string
from dataclasses import dataclass
from pathlib import Path

from flexrr.errors import InputError
from flexrr.lang.parse import read_text
from flexrr.lang.syntax import Pos

_PREFIX = re.compile(r"\s*\d+(\.\d*)?\s*:\s*")
_NAME = re.compile(r"[a-z][a-z0-9_\-]*")
_MODALITY = re.compile(r"\s*@\s*([^\s;]*)")
_DURATION = re.compile(r"\s*\[[^\]]*\]")
# str.lower() may change the length of non-ASCII characters and shift columns.
_ASCII_LOWER = str.maketrans(string.ascii_uppercase, string.ascii_lowercase)


@dataclass(frozen=True, slots=True)
class PlanLine:
    """One step as written: action (or flattened) name, arguments, optional modality, position."""

    name: str
    args: tuple[str, ...]
    modality: str | None
    pos: Pos
    modality_pos: Pos | None = None
    name_pos: Pos | None = None
    arg_pos: tuple[Pos, ...] = ()

    def arg_position(self, k: int) -> Pos:
        """Where argument ``k`` is written (the step's '(' when unknown)."""
        return self.arg_pos[k] if k < len(self.arg_pos) else self.pos

    def text(self) -> str:
        body = f"({' '.join((self.name, *self.args))})"
        return body if self.modality is None else f"{body} @{self.modality}"


def parse_plan_text(text: str, path: str = "<plan>") -> list[PlanLine]:
    """Parse plan text; every malformed line is an :class:`InputError` at its column."""
    lines: list[PlanLine] = []
    # Lines are split at '\n' only, as editors and the other readers count them
    # (str.splitlines would also split at form feeds and other separators).
    for number, raw in enumerate(text.split("\n"), start=1):
        line = raw.removesuffix("\r").split(";", 1)[0].translate(_ASCII_LOWER)
        if not line.strip():
            continue
        i = 0
        prefix = _PREFIX.match(line)
        if prefix:
            i = prefix.end()
        while i < len(line) and line[i].isspace():
            i += 1
        if i >= len(line) or line[i] != "(":
            raise InputError(path, number, i + 1, "expected '(' to start a plan step")
        close = line.find(")", i)
        if close < 0:
            raise InputError(path, number, i + 1, "unbalanced parentheses: '(' is never closed")
        if "(" in line[i + 1 : close]:
            raise InputError(path, number, line.index("(", i + 1) + 1, "unexpected '(' inside a plan step")
        words = [(w.group(0), w.start()) for w in re.finditer(r"\S+", line[i + 1 : close])]
        if not words:
            raise InputError(path, number, i + 1, "empty plan step '()'")
        for word, start in words:
            if not _NAME.fullmatch(word):
                raise InputError(path, number, i + 2 + start, f"'{word}' is not a valid name")
        rest = close + 1
        modality: str | None = None
        modality_pos: Pos | None = None
        mod = _MODALITY.match(line, rest)
        if mod:
            modality = mod.group(1)
            modality_pos = Pos(number, mod.start(1) + 1)
            if not _NAME.fullmatch(modality):
                raise InputError(
                    path,
                    number,
                    mod.start(1) + 1,
                    f"'{modality}' is not a valid modality name"
                    if modality
                    else "'@' must be followed by a modality name",
                )
            rest = mod.end()
        duration = _DURATION.match(line, rest)
        if duration:
            rest = duration.end()
        if line[rest:].strip():
            col = rest + len(line[rest:]) - len(line[rest:].lstrip()) + 1
            raise InputError(path, number, col, f"unexpected '{line[rest:].strip()}' after the plan step")
        at = [Pos(number, i + 2 + start) for _, start in words]
        lines.append(
            PlanLine(
                words[0][0],
                tuple(w for w, _ in words[1:]),
                modality,
                Pos(number, i + 1),
                modality_pos,
                at[0],
                tuple(at[1:]),
            )
        )
    return lines


def read_plan_file(path: str | Path) -> list[PlanLine]:
    """Read and parse a plan file (an empty plan is allowed: the goal may already hold)."""
    name = str(path)
    try:
        text = read_text(path, "a plan (one '(action args) @modality' per line)")
    except InputError as exc:
        if exc.message == "empty file":
            return []
        raise
    return parse_plan_text(text, name)
