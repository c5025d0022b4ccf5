"""The domains shipped with flexrr (thesis App. C), their problems and plans, found by name.

Each folder holds ``domain.pddl``, problems ``NAME.pddl``, plans ``NAME.plan``
and observed states ``NAME.json``. On the command line a DOMAIN argument may
be a folder name (``rover``), and PROBLEM, PLAN and STATE arguments may then
be file names inside it without their suffix (``fig6-2``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

SUFFIX = {"domain": ".pddl", "problem": ".pddl", "plan": ".plan", "state": ".json", "events": ".events.json"}


def root() -> Path:
    return Path(str(resources.files("flexrr.domains")))


def shipped() -> list[str]:
    """Names of the shipped domains."""
    return sorted(p.name for p in root().iterdir() if (p / "domain.pddl").is_file())


def files(domain: str) -> list[Path]:
    """Every problem, plan and state file shipped with ``domain``."""
    folder = root() / domain
    return sorted(
        p for p in folder.iterdir() if p.suffix in (".pddl", ".plan", ".json") and p.name != "domain.pddl"
    )


def resolve_domain(arg: str) -> str:
    """A path as given, or the path of a shipped domain called ``arg``."""
    if Path(arg).exists() or arg not in shipped():
        return arg
    return str(root() / arg / "domain.pddl")


def resolve_in(domain_path: str, arg: str, kind: str) -> str:
    """A path as given, or a file of that kind next to a shipped domain."""
    if Path(arg).exists():
        return arg
    folder = Path(domain_path).parent
    if folder.parent == root():
        candidate = folder / (arg + SUFFIX[kind])
        if candidate.is_file():
            return str(candidate)
    return arg
