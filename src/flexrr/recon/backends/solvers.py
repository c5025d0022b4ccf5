"""The solver modules ReCon's backends import (z3; HiGHS with numpy), inside a budget only when it pays.

Importing z3 takes ~0.05-0.1 s and HiGHS with numpy ~0.15-0.2 s (``python
bench/budgets.py --imports``): work that no clock check can interrupt. A
backend imports its solver when it first solves, inside the budget (the clock
of ``flexrr reconfigure`` starts with the command), through
:func:`solver_modules`: when the time left cannot pay for the import
(:data:`IMPORT_COST_S`), it raises :class:`~flexrr.deadline.OutOfTime` at
once — the answer would be ``timeout`` either way, and this one is not late.
With time enough, the import and the solver run as they always did; once
imported, a module costs nothing more in the process.

A long-lived caller (the supervisor, a library user reconfiguring under tight
budgets) calls :func:`preload` once at its start-up, outside any budget, so
that no repair pays for the import and none is refused for want of it;
:func:`preload_for` does so only when the import would take over a tenth of
the budget (a run under roomy budgets does not import HiGHS unless it uses it).
"""

from __future__ import annotations

import sys
from contextlib import suppress
from importlib import import_module
from importlib.util import find_spec
from types import ModuleType

from flexrr.deadline import Deadline

#: The solver modules each backend imports when it first solves (in import order).
SOLVER_MODULES: dict[str, tuple[str, ...]] = {
    "auto": ("numpy", "highspy"),
    "milp": ("numpy", "highspy"),
    "smt": ("z3",),
    "portfolio": ("z3", "numpy", "highspy"),
}
#: What importing each module costs on an idle machine, in seconds (about the slowest of
#: ``bench/budgets.py --imports`` there). Under load an import may take longer: the command line's
#: alarm (:func:`flexrr.deadline.alarm`) is the backstop there.
IMPORT_COST_S: dict[str, float] = {"z3": 0.1, "numpy": 0.17, "highspy": 0.05}


def is_installed(module: str) -> bool:
    """Whether ``module`` can be imported; found, not imported (an import inside a budget costs time)."""
    try:
        return find_spec(module) is not None
    except (ImportError, ValueError):  # ValueError: sys.modules[module] is None (a test's stand-in)
        return False


def import_cost(names: tuple[str, ...]) -> float:
    """What importing those of ``names`` not yet imported costs on an idle machine, in seconds."""
    return sum(IMPORT_COST_S.get(name, 0.0) for name in names if name not in sys.modules)


def solver_modules(names: tuple[str, ...], deadline: Deadline) -> tuple[ModuleType, ...]:
    """The modules ``names``, imported now if the time left pays for it, else :class:`OutOfTime` at once.

    An uninstalled module raises :class:`ImportError` as its import would.
    """
    deadline.require(import_cost(names))
    return tuple(import_module(name) for name in names)


def preload(backend: str) -> None:
    """Import backend ``backend``'s solvers now, outside any budget (those not installed are left to it)."""
    for name in SOLVER_MODULES.get(backend, ()):
        with suppress(ImportError):  # the backend reports it when it is used (the CLI checks the extras)
            import_module(name)


def preload_for(backend: str, budget_s: float) -> None:
    """:func:`preload`, if importing the solvers inside a budget of ``budget_s`` would take over a tenth of it."""
    if sum(IMPORT_COST_S.get(name, 0.0) for name in SOLVER_MODULES.get(backend, ())) > 0.1 * budget_s:
        preload(backend)
