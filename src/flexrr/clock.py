"""The process's CPU time, children included: what a repair or a job costs, beside its wall time."""

from __future__ import annotations

import os
import time


def cpu() -> float:
    """User and system CPU seconds of this process and its waited-for children so far."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


class Stopwatch:
    """Wall and CPU time since it was made."""

    __slots__ = ("cpu0", "wall0")

    def __init__(self) -> None:
        self.wall0, self.cpu0 = time.perf_counter(), cpu()

    def wall(self) -> float:
        return time.perf_counter() - self.wall0

    def cpu(self) -> float:
        return cpu() - self.cpu0
