"""ReCon backends: every one solves a :class:`~flexrr.recon.dmap.DmapInstance` behind one protocol.

:data:`BACKENDS` is the one registry: a factory per name (imported lazily, so
that z3 and HiGHS load only when used). :func:`backend` builds each backend
once per process; a backend is replaceable without touching the supervisor,
which asks for one by name. A backend imports its solver inside the budget,
only when the time left pays for it; :func:`preload` imports it ahead (see
:mod:`flexrr.recon.backends.solvers`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from flexrr.recon.backends.solvers import preload as preload
from flexrr.recon.dmap import DmapInstance
from flexrr.recon.result import BackendAnswer, Request


class Backend(Protocol):
    """Solve a DMAP instance by ``request.deadline`` (to within 10 %).

    ``bounds_changes``: the backend honours ``request.max_changes`` (what the
    most-slack tie-break of :mod:`flexrr.recon.policy` needs).
    """

    name: str
    bounds_changes: bool

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer: ...


def _auto() -> Backend:
    from flexrr.recon.backends.auto import AutoBackend

    return AutoBackend()


def _search() -> Backend:
    from flexrr.recon.backends.search import SearchBackend

    return SearchBackend()


def _smt() -> Backend:
    from flexrr.recon.backends.smt import SmtBackend

    return SmtBackend()


def _milp() -> Backend:
    from flexrr.recon.backends.milp import MilpBackend

    return MilpBackend()


def _portfolio() -> Backend:
    from flexrr.recon.backends.portfolio import PortfolioBackend

    return PortfolioBackend(backend)


#: Every backend by name, as a factory ("portfolio" runs several in parallel).
BACKENDS: dict[str, Callable[[], Backend]] = {
    "auto": _auto,
    "search": _search,
    "smt": _smt,
    "milp": _milp,
    "portfolio": _portfolio,
}
#: Every name :func:`flexrr.recon.reconfigure.reconfigure` accepts (the CLI's ``--backend`` choices).
BACKEND_NAMES = tuple(BACKENDS)
#: The backend to use when none is asked for: see :mod:`flexrr.recon.backends.auto` and bench/recon_scaling.py.
DEFAULT_BACKEND = "auto"

_BUILT: dict[str, Backend] = {}


def backend(name: str) -> Backend:
    """The backend called ``name``, built on first use and kept for the process (backends hold no state)."""
    built = _BUILT.get(name)
    if built is None:
        factory = BACKENDS.get(name)
        if factory is None:
            raise ValueError(f"unknown backend '{name}' (known: {', '.join(BACKENDS)})")
        built = _BUILT[name] = factory()
    return built


def resolve(chosen: str | Backend) -> Backend:
    """A backend given by name (from the registry) or as an object (as it is)."""
    return backend(chosen) if isinstance(chosen, str) else chosen
