"""The ``portfolio`` backend: several backends in parallel processes, the first definitive answer wins."""

from __future__ import annotations

import multiprocessing as mp
import time
from collections.abc import Callable
from contextlib import suppress
from dataclasses import replace
from queue import Empty
from typing import Any

from flexrr.deadline import Deadline, OutOfTime
from flexrr.recon.backends.solvers import SOLVER_MODULES, solver_modules
from flexrr.recon.dmap import DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Request

#: The backends a portfolio runs.
PORTFOLIO = ("search", "milp", "smt")


class PortfolioBackend:
    """Run :data:`PORTFOLIO` in forked processes; the others are stopped once one answers definitively.

    The solvers' modules are imported before forking, so that no worker pays
    for importing z3 or HiGHS on its own (those the time left pays for). A
    worker is started only while the time left pays for its start and for
    stopping them all (:class:`_Costs`, measured), and the answers are awaited
    until what is left only pays for stopping them: the forks and the join are
    inside the budget. The answer names its ``solver``.
    """

    name = "portfolio"
    bounds_changes = False

    def __init__(self, make: Callable[[str], Any], names: tuple[str, ...] = PORTFOLIO) -> None:
        self.make = make  # the registry's factory by name (flexrr.recon.backends.backend)
        self.names = names

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer:
        deadline = request.deadline
        _preload(self.make, self.names, deadline)
        # the workers stop a little early, so that their answers are in before the portfolio's budget ends
        inner = replace(request, deadline=deadline.within(0.95 * deadline.left() - 0.02))
        if inner.deadline.expired():  # not even the time to start them
            return BackendAnswer(
                Answer.TIMEOUT, detail="too little time left to start the workers", solver="portfolio"
            )
        ctx = mp.get_context("fork")
        queue: Any = ctx.Queue()
        procs: list[Any] = []
        try:
            for name in self.names:
                if procs and deadline.left() < _COSTS.start + _COSTS.stop:  # the next start would be late
                    break
                proc = ctx.Process(
                    target=_worker, args=(self.make, name, instance, inner, queue), daemon=True
                )
                procs.append(_COSTS.started(proc))
            # stop waiting when what is left only pays for stopping the workers
            return _collect(queue, len(procs), deadline.within(deadline.left() - _COSTS.stop), request)
        finally:
            _COSTS.stopped(procs)


class _Costs:
    """What starting one worker (a fork) and stopping them all cost here: the last measured, in seconds.

    A fork copies the page tables of the whole process (its task, z3, HiGHS):
    a few ms on an idle machine, 30-60 ms on two loaded cores. The first
    worker is always started (when there is time for it to run at all), so
    that every call measures the start again.
    """

    def __init__(self) -> None:
        self.start = 0.01
        self.stop = 0.01

    def started(self, proc: Any) -> Any:
        t0 = time.perf_counter()
        proc.start()
        self.start = time.perf_counter() - t0
        return proc

    def stopped(self, procs: list[Any]) -> None:
        """Kill every worker still running, then wait for them all (they die in parallel)."""
        t0 = time.perf_counter()
        for proc in procs:
            if proc.is_alive():
                proc.kill()
        for proc in procs:
            proc.join(timeout=1)
        if procs:
            self.stop = time.perf_counter() - t0


_COSTS = _Costs()


def _collect(queue: Any, pending: int, until: Deadline, request: Request) -> BackendAnswer:
    """The first definitive answer of ``pending`` workers by ``until``, else the first reconfiguration."""
    best: BackendAnswer | None = None
    wants_optimum = request.minimal_change or request.objective is not None
    while pending and not until.expired():
        try:
            answer: BackendAnswer = queue.get(timeout=max(0.001, until.left()))
        except Empty:
            break
        pending -= 1
        definitive = answer.status is Answer.INFEASIBLE or (
            answer.status is Answer.RECONFIGURED and (answer.optimal or not wants_optimum)
        )
        if definitive:
            return answer
        if answer.status is Answer.RECONFIGURED and best is None:
            best = answer
    if best is not None:
        return best
    return BackendAnswer(Answer.TIMEOUT, detail="no backend answered within the budget", solver="portfolio")


def _preload(make: Callable[[str], Any], names: tuple[str, ...], deadline: Deadline) -> None:
    """Build the backends and import their solvers before forking, so that no worker pays for it alone.

    Only the solvers the time left pays for: a worker whose solver is not
    loaded then finds too little time to load it too, and answers ``timeout``
    (one whose solver is not installed says so).
    """
    for name in names:
        make(name)
        with suppress(OutOfTime, ImportError):
            solver_modules(SOLVER_MODULES.get(name, ()), deadline)


def _worker(
    make: Callable[[str], Any], name: str, instance: DmapInstance, request: Request, queue: Any
) -> None:
    try:
        answer = make(name).solve(instance, request)
    except Exception as exc:  # a backend's failure must not hang the portfolio
        answer = BackendAnswer(Answer.UNSUPPORTED, detail=f"{type(exc).__name__}: {exc}")
    queue.put(replace(answer, solver=name))
