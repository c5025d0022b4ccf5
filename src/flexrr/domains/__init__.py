"""The domains shipped with flexrr (thesis App. C), their problems and plans, found by name.

Each folder holds ``domain.pddl``, problems ``NAME.pddl``, plans ``NAME.plan``
and observed states ``NAME.json``. On the command line a DOMAIN argument may
be a folder name (``rover``), and PROBLEM, PLAN and STATE arguments may then
be file names inside it without their suffix (``fig6-2``).
"""

from __future__ import annotations

import os
from pathlib import Path

from flexrr.errors import UsageError, shorten

SUFFIX = {"domain": ".pddl", "problem": ".pddl", "plan": ".plan", "state": ".json", "events": ".events.json"}


def root() -> Path:
    """The folder of the shipped domains (this package's own; importlib.resources is not imported for it)."""
    return Path(__file__).resolve().parent


def shipped() -> list[str]:
    """Names of the shipped domains."""
    return sorted(p.name for p in root().iterdir() if (p / "domain.pddl").is_file())


def files(domain: str) -> list[Path]:
    """Every problem, plan and state file shipped with ``domain``."""
    folder = root() / domain
    return sorted(
        p for p in folder.iterdir() if p.suffix in (".pddl", ".plan", ".json") and p.name != "domain.pddl"
    )


def written_as_path(arg: str) -> bool:
    """Whether ``arg`` is written as a path (``./rover``, ``rover.pddl``, ``a/b``), not as a bare name."""
    return arg.startswith((".", "~")) or "/" in arg or os.sep in arg or Path(arg).suffix != ""


def resolve_domain(arg: str) -> str:
    """A path as given, or the path of a shipped domain called ``arg``.

    A shipped name wins over a folder of the same name in the working
    directory: ``arg`` is taken as a path only when it is a file or is written
    as a path (:func:`written_as_path`). A bare name that is neither is a
    :class:`UsageError` listing the shipped domains.
    """
    if Path(arg).is_file() or written_as_path(arg):
        return arg
    if arg in shipped():
        return str(root() / arg / "domain.pddl")
    raise UsageError(
        f"no shipped domain '{shorten(arg)}' and no file of that name "
        f"(shipped: {', '.join(shipped())}; a path to a domain file is accepted too)"
    )


def resolve_in(domain_path: str, arg: str, kind: str) -> str:
    """A path as given, or a file of that kind next to a shipped domain.

    As for :func:`resolve_domain`, a shipped name wins over a folder of that
    name; an unknown bare name beside a shipped domain lists what it ships.
    """
    if Path(arg).is_file() or written_as_path(arg):
        return arg
    folder = Path(domain_path).parent
    if folder.parent != root():
        return arg  # not a shipped domain: the name is a path, and reading it says what is wrong
    candidate = folder / (arg + SUFFIX[kind])
    if candidate.is_file():
        return str(candidate)
    names = [p.name.removesuffix(SUFFIX[kind]) for p in files(folder.name) if _is_kind(p, kind)]
    raise UsageError(
        f"no {kind} '{shorten(arg)}' shipped with {folder.name} and no file of that name "
        f"(shipped: {', '.join(names) or 'none'}; a path to a file is accepted too)"
    )


def _is_kind(path: Path, kind: str) -> bool:
    if kind == "events":
        return path.name.endswith(".events.json")
    if kind == "state":
        return path.suffix == ".json" and not path.name.endswith(".events.json")
    return path.suffix == SUFFIX[kind]
