"""ReCon backends: every one solves a :class:`~flexrr.recon.dmap.DmapInstance` behind one protocol.

The registry is an explicit dict; a backend is replaceable without touching
the supervisor, which asks for one by name.
"""

from __future__ import annotations

from typing import Protocol

from flexrr.recon.dmap import DmapInstance
from flexrr.recon.result import BackendAnswer, Request


class Backend(Protocol):
    """Solve a DMAP instance by ``request.deadline`` (to within 10 %)."""

    name: str

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer: ...


def registry() -> dict[str, Backend]:
    """Every backend by name (imported lazily: z3 and HiGHS load only when used)."""
    from flexrr.recon.backends.auto import AutoBackend
    from flexrr.recon.backends.milp import MilpBackend
    from flexrr.recon.backends.search import SearchBackend
    from flexrr.recon.backends.smt import SmtBackend

    return {"auto": AutoBackend(), "search": SearchBackend(), "smt": SmtBackend(), "milp": MilpBackend()}


#: Every name :func:`flexrr.recon.reconfigure.reconfigure` accepts ("portfolio" runs several in parallel).
BACKEND_NAMES = ("auto", "search", "smt", "milp", "portfolio")
#: The backend to use when none is asked for: see :mod:`flexrr.recon.backends.auto` and bench/recon_scaling.py.
DEFAULT_BACKEND = "auto"
