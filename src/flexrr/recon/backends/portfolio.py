"""The ``portfolio`` backend: several backends in parallel processes, the first definitive answer wins."""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable
from dataclasses import replace
from queue import Empty
from typing import Any

from flexrr.recon.backends.milp import available
from flexrr.recon.dmap import DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Request

#: The backends a portfolio runs.
PORTFOLIO = ("search", "milp", "smt")


class PortfolioBackend:
    """Run :data:`PORTFOLIO` in forked processes; the others are stopped once one answers definitively.

    The solvers' modules are imported before forking, so that no worker pays
    for importing z3 or HiGHS on its own. The answer names its ``solver``.
    """

    name = "portfolio"
    bounds_changes = False

    def __init__(self, make: Callable[[str], Any], names: tuple[str, ...] = PORTFOLIO) -> None:
        self.make = make  # the registry's factory by name (flexrr.recon.backends.backend)
        self.names = names

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer:
        deadline = request.deadline
        _preload(self.names)
        ctx = mp.get_context("fork")
        queue: Any = ctx.Queue()
        procs = []
        # the workers stop a little early, so that their answers are in before the portfolio's budget ends
        inner = replace(request, deadline=deadline.within(0.95 * deadline.left() - 0.02))
        for name in self.names:
            proc = ctx.Process(target=_worker, args=(self.make, name, instance, inner, queue), daemon=True)
            proc.start()
            procs.append(proc)
        best: BackendAnswer | None = None
        pending = len(procs)
        wants_optimum = request.minimal_change or request.objective is not None
        try:
            while pending and not deadline.expired():
                try:
                    answer = queue.get(timeout=max(0.001, deadline.left()))
                except Empty:
                    break
                pending -= 1
                definitive = answer.status is Answer.INFEASIBLE or (
                    answer.status is Answer.RECONFIGURED and (answer.optimal or not wants_optimum)
                )
                if definitive:
                    return answer  # type: ignore[no-any-return]
                if answer.status is Answer.RECONFIGURED and best is None:
                    best = answer
        finally:
            for proc in procs:
                if proc.is_alive():
                    proc.kill()
                proc.join(timeout=1)
        if best is not None:
            return best
        return BackendAnswer(
            Answer.TIMEOUT, detail="no backend answered within the budget", solver="portfolio"
        )


def _preload(names: tuple[str, ...]) -> None:
    if "smt" in names:
        import z3  # noqa: F401
    if "milp" in names and available():
        import highspy  # noqa: F401
        import numpy  # noqa: F401


def _worker(
    make: Callable[[str], Any], name: str, instance: DmapInstance, request: Request, queue: Any
) -> None:
    try:
        answer = make(name).solve(instance, request)
    except Exception as exc:  # a backend's failure must not hang the portfolio
        answer = BackendAnswer(Answer.UNSUPPORTED, detail=f"{type(exc).__name__}: {exc}")
    queue.put(replace(answer, solver=name))
