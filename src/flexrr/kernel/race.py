"""A race in one process: the kernel attempts against replanning from scratch, the kernels on a CPU ration.

Kernel replanning pays off when a kernel is near; when every kernel is a
dead end that the relaxation cannot see (relaxed-reachable, yet no plan
reaches it), the attempts cost their searches and replanning from scratch
comes after them. Racing bounds that price: the kernel attempts run in a
helper thread, replanning from scratch in the caller's, and the kernels'
thread may spend at most ``max(head_start_s, share × scratch's CPU)``
seconds of CPU. It runs alone for its head start (a near kernel is found
in that time and scratch never starts), then the two share the processor
with the kernels held to ``share`` of what scratch has spent. The first
answer stops the other: a patch stops scratch, a plan from scratch stops
the kernels, and kernels that gave up leave scratch alone. So a repair
costs at most scratch's own CPU time plus ``max(head_start_s, share ×
scratch)`` (plus thread switches), and a kernel found in ``head_start_s``
costs what it costs without a race.

Both sides see the race only through the clocks of their
:class:`~flexrr.deadline.Deadline`: the kernels' clock counts their own CPU
seconds and blocks while they are over their ration; scratch's counts wall
seconds and blocks during the head start. A clock whose side has lost
returns ``inf``, so the searches there end at their next deadline check
(as a timeout).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

from flexrr.deadline import Deadline

K = TypeVar("K")
S = TypeVar("S")

_WAIT_S = 0.005  # how long a blocked clock sleeps between looks at the other side (it is also woken)


@dataclass(frozen=True, slots=True)
class RaceResult(Generic[K, S]):
    """What each side returned (``None``: it lost, or did not run) and whether the kernels won."""

    kernel: K | None
    scratch: S | None
    kernel_won: bool


class _Race:
    def __init__(self, share: float, head_start_s: float) -> None:
        self.share = share
        self.head_start_s = head_start_s
        self.lock = threading.Condition()
        self.kernel_cpu = 0.0
        self.scratch_cpu = 0.0
        self.kernel_done = False
        self.kernel_won = False
        self.scratch_done = False
        self.kernel0 = 0.0
        self.scratch0 = time.thread_time()

    def kernel_clock(self) -> float:
        """CPU seconds of the kernels' thread; blocks while they are over their ration; ``inf`` once they lost."""
        used = time.thread_time() - self.kernel0
        with self.lock:
            if self.kernel_cpu < self.head_start_s <= used:
                self.lock.notify_all()  # the head start is over: scratch may begin
            self.kernel_cpu = used
            while not self.scratch_done and used > max(self.head_start_s, self.share * self.scratch_cpu):
                self.lock.wait(_WAIT_S)
            return math.inf if self.scratch_done else used

    def scratch_clock(self) -> float:
        """Wall seconds; blocks during the kernels' head start; ``inf`` once a patch is found."""
        used = time.thread_time() - self.scratch0
        with self.lock:
            self.scratch_cpu = used
            if self.share * used >= self.kernel_cpu:
                self.lock.notify_all()  # the kernels may go on
            while not self.kernel_done and self.kernel_cpu < self.head_start_s:
                self.lock.wait(_WAIT_S)
            if self.kernel_won:
                return math.inf
        return time.perf_counter()


def race(
    kernels: Callable[[Deadline], K | None],
    scratch: Callable[[Deadline], S],
    budgets: tuple[float, float],
    share: float,
    head_start_s: float,
) -> RaceResult[K, S]:
    """Run ``kernels`` (in a helper thread) against ``scratch`` (here), as the module's docstring says.

    ``kernels(deadline)`` returns a repair or ``None`` (no patch); its
    deadline is ``budgets[0]`` of its own CPU seconds. ``scratch(deadline)``
    gets ``budgets[1]`` wall seconds. An exception on either side is raised
    here (after the other side has stopped).
    """
    if not 0 < share <= 1:
        raise ValueError("the kernels' share must be in (0, 1]")
    state = _Race(share, max(0.0, head_start_s))
    found: list[K | None] = [None]
    failure: list[BaseException] = []

    def run_kernels() -> None:
        state.kernel0 = time.thread_time()
        try:
            found[0] = kernels(Deadline(budgets[0], state.kernel_clock))
        except BaseException as exc:  # re-raised in the caller's thread
            failure.append(exc)
        with state.lock:
            state.kernel_done = True
            state.kernel_won = found[0] is not None and not state.scratch_done
            state.lock.notify_all()

    thread = threading.Thread(target=run_kernels, name="kernel-attempts", daemon=True)
    thread.start()
    try:
        result: S | None = scratch(Deadline.after(budgets[1], state.scratch_clock))
    finally:
        with state.lock:
            state.scratch_done = not state.kernel_won
            state.lock.notify_all()
        thread.join()
    if failure:
        raise failure[0]
    if state.kernel_won:
        return RaceResult(found[0], None, True)
    return RaceResult(None, result, False)
