"""Argument types and the parser class of the ``flexrr`` command: every number is checked at the edge.

``type=number(low=0)`` accepts a finite float of at least 0 and turns ``nan``,
``inf`` and ``-1`` into a usage error (exit 2) that names the flag. The parser
class prints a sub-command's own usage for a typo in one of its flags, with
the closest flag it knows (difflib), and under ``--json`` also the error as a
JSON object on standard output.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import sys
from collections.abc import Callable
from typing import NoReturn

from flexrr.errors import shorten


def number(
    low: float | None = None, high: float | None = None, *, strict_low: bool = False
) -> Callable[[str], float]:
    """An argparse type: a finite float in ``[low, high]`` (``(low, high]`` with ``strict_low``)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{shorten(text)}' is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text.strip()} is not a finite number")
        if low is not None and (value <= low if strict_low else value < low):
            raise argparse.ArgumentTypeError(f"{text.strip()} must be {'>' if strict_low else '≥'} {low:g}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"{text.strip()} must be ≤ {high:g}")
        return value

    parse.__name__ = "number"
    return parse


def json_error(
    message: str, path: str | None = None, line: int | None = None, column: int | None = None
) -> None:
    """Print ``{"error": {"file", "line", "column", "message"}}`` on standard output."""
    doc = {"error": {"file": path, "line": line, "column": column, "message": message}}
    sys.stdout.write(json.dumps(doc) + "\n")


def wants_json(argv: list[str]) -> bool:
    return "--json" in argv


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors say which flag was meant, in the sub-command's own usage."""

    def error(self, message: str) -> NoReturn:
        message = shorten(message)
        self.print_usage(sys.stderr)
        if wants_json(sys.argv[1:] if _ARGV is None else _ARGV):
            json_error(f"{self.prog}: {message}")
        self.exit(2, f"{self.prog}: error: {message}\n")

    def suggest(self, unknown: list[str]) -> str:
        """``unrecognized arguments: --jsn (did you mean --json?)``."""
        known = [o for a in self._actions for o in a.option_strings]
        hints = []
        for word in unknown:
            if word.startswith("-"):
                close = difflib.get_close_matches(word.split("=", 1)[0], known, n=1, cutoff=0.6)
                if close:
                    hints.append(f"{word} (did you mean {close[0]}?)")
                    continue
            hints.append(word)
        return "unrecognized arguments: " + " ".join(hints)


#: The argument list of the call being parsed (None: sys.argv), for ``--json`` in errors.
_ARGV: list[str] | None = None


def parse(parser: Parser, argv: list[str]) -> argparse.Namespace:
    """Parse ``argv``; an unknown flag is reported by the sub-command that was given it."""
    global _ARGV
    _ARGV = argv
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        command = getattr(args, "command", None)
        sub = _subparser(parser, command)
        target = sub if sub is not None else parser
        target.error(target.suggest(unknown))
    return args


def _subparser(parser: Parser, command: str | None) -> Parser | None:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction) and command in action.choices:
            found = action.choices[command]
            return found if isinstance(found, Parser) else None
    return None
