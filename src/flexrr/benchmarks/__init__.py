"""Public benchmark problems shipped with flexrr for the campaigns that need them (§8.5).

``zenotravel-numeric/`` holds the IPC-2002 numeric ZenoTravel domain and its
20 problems, byte for byte; ``zenotravel-hard/`` the §8.5 variant of the
domain in which an aircraft refuels only in a city with a station. Where they
come from and under which terms: ``SOURCES.md`` beside this file.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def root() -> Path:
    """The folder of the shipped benchmarks (inside the installed package)."""
    return Path(str(resources.files("flexrr.benchmarks")))


def zenotravel_numeric() -> Path:
    """The IPC-2002 numeric ZenoTravel folder: ``domain.pddl`` and ``p01.pddl`` … ``p20.pddl``."""
    return root() / "zenotravel-numeric"


def zenotravel_hard_domain() -> Path:
    """§8.5's hard ZenoTravel domain (refuel only at a station)."""
    return root() / "zenotravel-hard" / "domain.pddl"
