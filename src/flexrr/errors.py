"""Errors that flexrr reports to a user: bad input, located in a file.

Every problem with a domain, problem, plan or state file becomes an
:class:`InputError` carrying the file, line and column, so that the CLI can
print ``file:line:column: message`` and exit with status 2 instead of showing
a traceback. Messages echo what the user wrote, so every word of one is capped
at :data:`WORD_LIMIT` characters (:func:`shorten`): a 1 MB identifier comes
back as its first 80 characters and an ellipsis, not as a 1 MB line.
"""

from __future__ import annotations

import re

#: The longest word (a run of non-blank characters) a message shows whole; a path may be longer.
WORD_LIMIT = 80
PATH_LIMIT = 240


def shorten(text: str, limit: int = WORD_LIMIT) -> str:
    """``text`` with every word longer than ``limit`` cut to ``limit`` characters and an ellipsis.

    A word that holds a ``/`` (a path, or ``path:line:column:``) keeps up to :data:`PATH_LIMIT`.
    """
    if len(text) <= limit:
        return text

    def cut(match: re.Match[str]) -> str:
        word = match.group(0)
        most = max(limit, PATH_LIMIT) if "/" in word or "\\" in word else limit
        return word if len(word) <= most else word[:most] + "…"

    return re.sub(r"\S{" + str(limit + 1) + ",}", cut, text)


class FlexrrError(Exception):
    """Base class of every error flexrr raises on purpose."""

    def __init__(self, *args: object) -> None:
        super().__init__(*(shorten(a) if isinstance(a, str) else a for a in args))


class InputError(FlexrrError):
    """A malformed or inconsistent input file, located at ``path:line:column``."""

    def __init__(self, path: str, line: int, column: int, message: str) -> None:
        super().__init__(f"{path}:{line}:{column}: {message}")
        self.path = shorten(path)
        self.line = line
        self.column = column
        self.message = shorten(message)


class UsageError(FlexrrError):
    """A command-line call that cannot be carried out as written."""
