"""Which solver modules each ReCon backend imports, and importing them ahead of a budget."""

from __future__ import annotations

import importlib

#: The solver modules each backend imports when it first solves.
SOLVER_MODULES: dict[str, tuple[str, ...]] = {
    "auto": ("highspy", "numpy"),
    "milp": ("highspy", "numpy"),
    "smt": ("z3",),
    "portfolio": ("highspy", "numpy", "z3"),
}


def preload(name: str) -> None:
    """Import the solvers backend ``name`` uses now (the CLI counts them as start-up, as a library caller would)."""
    for module in SOLVER_MODULES.get(name, ()):
        importlib.import_module(module)
