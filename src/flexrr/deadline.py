"""Time budgets: one :class:`Deadline`, started when a command or a library call starts, passed down.

A budget covers the whole answer — loading, grounding, model building,
search, checking. The CLI creates the deadline as the command starts and
hands it to every phase; a library call (:func:`flexrr.plan.planner.plan`,
:func:`flexrr.recon.reconfigure.reconfigure`) creates one from its
``timeout_s`` unless it is given one. Phases that loop check
:meth:`Deadline.check` often (it raises :class:`OutOfTime`); solvers are
given :meth:`Deadline.left`. The entry points turn :class:`OutOfTime` into
their ``timeout`` answer.

:func:`budget` is the one check of a budget given by a user: a positive,
finite number of seconds (NaN, zero, negative or infinite budgets are usage
errors).
"""

from __future__ import annotations

import argparse
import math
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TypeVar

from flexrr.errors import UsageError

Clock = Callable[[], float]
T = TypeVar("T")


class OutOfTime(Exception):
    """The deadline passed before the answer was complete."""


def budget(value: float, name: str = "--timeout") -> float:
    """``value`` if it is a usable budget in seconds, else a :class:`UsageError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UsageError(f"{name} must be a number of seconds")
    if not math.isfinite(value) or value <= 0:
        raise UsageError(f"{name} must be a positive, finite number of seconds (got {value!r})")
    return float(value)


def seconds(text: str) -> float:
    """An argparse ``type`` for a budget: a positive, finite number of seconds (else exit 2 with usage)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text[:40]!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(
            f"a budget must be a positive, finite number of seconds, not {text[:40]!r}"
        )
    return value


@dataclass(frozen=True, slots=True)
class Deadline:
    """A point in time on ``clock`` (monotonic seconds) by which an answer is due."""

    at: float
    clock: Clock = field(default=time.perf_counter, compare=False)

    @classmethod
    def after(cls, seconds: float, clock: Clock = time.perf_counter) -> Deadline:
        """The deadline ``seconds`` from now (``math.inf``: none)."""
        if math.isnan(seconds):
            raise ValueError("a budget cannot be NaN")
        return cls(clock() + max(0.0, seconds), clock)

    @classmethod
    def none(cls) -> Deadline:
        return cls(math.inf)

    def left(self) -> float:
        """Seconds until the deadline, never negative."""
        return max(0.0, self.at - self.clock())

    def expired(self) -> bool:
        return self.clock() >= self.at

    def check(self) -> None:
        """Raise :class:`OutOfTime` when the deadline has passed."""
        if self.clock() >= self.at:
            raise OutOfTime

    def require(self, seconds: float) -> None:
        """Raise :class:`OutOfTime` unless at least ``seconds`` are left.

        Called before a step that cannot check the clock while it runs (a
        solver's import, say), with what that step costs: so that it never
        starts just before the deadline and ends after it.
        """
        if self.clock() + seconds > self.at:
            raise OutOfTime

    def within(self, seconds: float) -> Deadline:
        """The earlier of this deadline and ``seconds`` from now (a phase's share of the budget)."""
        return Deadline(min(self.at, self.clock() + max(0.0, seconds)), self.clock)

    def share(self, fraction: float) -> Deadline:
        """The point ``fraction`` of the time left from now (0 < fraction <= 1)."""
        now = self.clock()
        if math.isinf(self.at):
            return self
        return Deadline(now + fraction * max(0.0, self.at - now), self.clock)

    def ticking(self, items: Iterable[T], every: int = 256) -> Iterator[T]:
        """``items``, checking the deadline before the first and then every ``every`` of them."""
        for k, item in enumerate(items):
            if k % every == 0:
                self.check()
            yield item

    def ms_left(self) -> int:
        """Whole milliseconds left, at least 1 (solvers' timeouts in ms take 0 as "none")."""
        left = self.left()
        return 2**31 - 1 if math.isinf(left) else max(1, min(2**31 - 1, int(left * 1000)))


def deadline_of(timeout: float | Deadline) -> Deadline:
    """The deadline of a library call: the caller's, or ``timeout`` seconds from now."""
    return timeout if isinstance(timeout, Deadline) else Deadline.after(timeout)


@contextmanager
def alarm(deadline: Deadline, grace_s: float = 0.0) -> Iterator[None]:
    """Raise :class:`OutOfTime` in the main thread when ``deadline`` (+ ``grace_s``) passes.

    The backstop of a command's budget for what cannot check the clock itself
    (the Lark parser reading one large file); a no-op off the main thread, for
    an infinite deadline, or where ``setitimer`` does not exist.
    """
    usable = (
        hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
        and math.isfinite(deadline.at)
    )
    if not usable:
        yield
        return

    def ring(signum: int, frame: object) -> None:
        if _HELD.depth:
            _HELD.pending = True  # raised by held_alarm as its step ends
            return
        raise OutOfTime

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, max(1e-4, deadline.left() + grace_s))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        _HELD.pending = False


class _Held:
    """How many :func:`held_alarm` blocks the main thread is in, and whether :func:`alarm` rang meanwhile."""

    depth = 0
    pending = False


_HELD = _Held()


@contextmanager
def held_alarm() -> Iterator[None]:
    """Hold back :func:`alarm`'s :class:`OutOfTime` while a step runs that an exception would make longer.

    An alarm that rings meanwhile is raised as the step ends. Lark, stopped
    while it loads its cached parser tables, builds them again from the
    grammar (~1 s). The signal itself is not blocked: with other threads
    running, the kernel would deliver it through one of them and Python
    would still run the handler in the main thread; the handler sees the
    hold instead. A no-op off the main thread (no alarm rings there).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _HELD.depth += 1
    try:
        yield
    finally:
        _HELD.depth -= 1
        rang = _HELD.depth == 0 and _HELD.pending
        if _HELD.depth == 0:
            _HELD.pending = False
    if rang:
        raise OutOfTime
