"""The process's CPU time, children included: what a repair or a job costs, beside its wall time."""

from __future__ import annotations

import os
import time


def cpu() -> float:
    """User and system CPU seconds of this process and its waited-for children so far."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def fine_cpu() -> float:
    """CPU seconds of this process on a nanosecond clock, and of its reaped children (the ReCon portfolio).

    :func:`cpu` (``os.times``) counts in clock ticks (10 ms): most reconfigurations take less than one tick,
    and their CPU time would read 0; the campaigns time each repair with this one.
    """
    t = os.times()
    return time.process_time() + t.children_user + t.children_system


class Stopwatch:
    """Wall and CPU time since it was made."""

    __slots__ = ("cpu0", "wall0")

    def __init__(self) -> None:
        self.wall0, self.cpu0 = time.perf_counter(), cpu()

    def wall(self) -> float:
        return time.perf_counter() - self.wall0

    def cpu(self) -> float:
        return cpu() - self.cpu0
