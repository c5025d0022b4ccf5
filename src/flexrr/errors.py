"""Errors that flexrr reports to a user: bad input, located in a file.

Every problem with a domain, problem, plan or state file becomes an
:class:`InputError` carrying the file, line and column, so that the CLI can
print ``file:line:column: message`` and exit with status 2 instead of showing
a traceback.
"""

from __future__ import annotations


class FlexrrError(Exception):
    """Base class of every error flexrr raises on purpose."""


class InputError(FlexrrError):
    """A malformed or inconsistent input file, located at ``path:line:column``."""

    def __init__(self, path: str, line: int, column: int, message: str) -> None:
        super().__init__(f"{path}:{line}:{column}: {message}")
        self.path = path
        self.line = line
        self.column = column
        self.message = message


class UsageError(FlexrrError):
    """A command-line call that cannot be carried out as written."""
