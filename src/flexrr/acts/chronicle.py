"""The Temporal Reasoner of ActS (Fig. 9.5): a chronicle recognition system in the sense of Dousson.

Semantics (what the tests check against a brute-force search): the reasoner
is fed, tick by tick, the time τ and the events of that tick. A chronicle is
*recognised at τ* when, among the events received since its previous
recognition (strictly j than it) up to τ,

* pattern chronicle (Fig. 9.3): distinct events can be assigned to its
  patterns, by name and arguments, whose times satisfy every constraint;
* counting chronicle (Fig. 9.4): for each ``occurs((N, +oo), E, (t, t+W))``
  at least N events E lie in the window [τ-W, τ] (t = τ-W is the best start:
  with no upper bound, an i window holds no more events than this one).

On recognition its partial instances are dropped, so every event serves one
recognition of a chronicle; every chronicle sees every event.

How (Dousson): the constraints of a pattern chronicle form a simple temporal
network, made minimal once at load time (Floyd–Warshall on (bound, strict)
pairs). A partial instance is the tuple of the times bound so far; an event
extends every instance with a free matching pattern whose bounds, read off the
minimal network, it meets — the minimal network being decomposable, that check
against the bound times alone is exact. After each tick an instance is killed
as soon as a pattern still free has a deadline (the earliest ``t_b + d[b][u]``)
that is not j than τ: no event can come in time any more. Counting
chronicles keep, per ``occurs``, the times of the last W seconds only.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from flexrr.acts.interpret import TimedEvent
from flexrr.acts.knowledge import Chronicle, Direction, EventTerm
from flexrr.acts.network import minimal_network

log = logging.getLogger(__name__)

MAX_INSTANCES = 10_000


@dataclass(frozen=True, slots=True)
class Recognition:
    """A chronicle recognised at ``time``, the direction it asks for and the event it emits."""

    chronicle: str
    time: float
    direction: Direction
    emitted: str


Times = tuple[float | None, ...]


class PatternRecogniser:
    """Partial instances of one pattern chronicle, advanced by events and killed at their deadlines."""

    def __init__(self, chronicle: Chronicle) -> None:
        self.chronicle = chronicle
        n = len(chronicle.patterns)
        network = minimal_network(n, chronicle.constraints)
        if network is None:
            raise ValueError(f"chronicle {chronicle.name}: its constraints can never hold")
        self.n = n
        self.d = network
        self.slots: dict[EventTerm, tuple[int, ...]] = {}
        for k, p in enumerate(chronicle.patterns):
            self.slots[p.event] = (*self.slots.get(p.event, ()), k)
        self.instances: list[tuple[Times, float]] = []  # (times, deadline); the empty root is implicit
        self.root: Times = (None,) * n

    def live(self) -> int:
        return len(self.instances)

    def reset(self) -> None:
        self.instances = []

    def _extends(self, times: Times, slot: int, t: float) -> bool:
        d = self.d
        for b, tb in enumerate(times):
            if tb is None:
                continue
            w, strict = d[b][slot]  # t - tb <= w
            if (t - tb >= w) if strict else (t - tb > w):
                return False
            w, strict = d[slot][b]  # tb - t <= w
            if (tb - t >= w) if strict else (tb - t > w):
                return False
        return True

    def _deadline(self, times: Times) -> float:
        d = self.d
        deadline = math.inf
        for u, tu in enumerate(times):
            if tu is not None:
                continue
            for b, tb in enumerate(times):
                if tb is not None:
                    limit = tb + d[b][u][0]
                    if limit < deadline:
                        deadline = limit
        return deadline

    def feed(self, event: TimedEvent) -> bool:
        """Advance the instances by one event; True when one of them completes (the chronicle is recognised)."""
        slots = self.slots.get(event.event)
        if slots is None:
            return False
        t = event.time
        grown: list[tuple[Times, float]] = []
        for times, _ in [(self.root, math.inf), *self.instances]:
            for slot in slots:
                if times[slot] is not None or not self._extends(times, slot, t):
                    continue
                new = (*times[:slot], t, *times[slot + 1 :])
                if None not in new:
                    return True
                grown.append((new, self._deadline(new)))
        self.instances.extend(grown)
        if len(self.instances) > MAX_INSTANCES:
            log.warning(
                "chronicle %s: more than %d partial instances, dropping the oldest",
                self.chronicle.name,
                MAX_INSTANCES,
            )
            del self.instances[: len(self.instances) - MAX_INSTANCES]
        return False

    def close(self, now: float) -> None:
        """The tick at ``now`` is over: kill every instance that a j event can no longer complete."""
        self.instances = [inst for inst in self.instances if inst[1] > now]


class CountingRecogniser:
    """The occurrence times of each ``occurs`` of one counting chronicle over its window."""

    def __init__(self, chronicle: Chronicle) -> None:
        self.chronicle = chronicle
        self.counts = tuple((o.event, o.minimum, o.window, deque[float]()) for o in chronicle.occurs)

    def live(self) -> int:
        return sum(len(q) for *_, q in self.counts)

    def reset(self) -> None:
        for *_, q in self.counts:
            q.clear()

    def feed(self, event: TimedEvent) -> bool:
        for name, _, _, q in self.counts:
            if name == event.event:
                q.append(event.time)
        return False

    def close(self, now: float) -> bool:
        """Drop occurrences older than their window; True when every count is reached at ``now``."""
        met = True
        for _, minimum, window, q in self.counts:
            start = now - window
            while q and q[0] < start:
                q.popleft()
            if len(q) < minimum:
                met = False
        return met


class TemporalReasoner:
    """Several chronicles recognised at once over one stream of timed events (``TemporalReasoner`` of Alg. 11)."""

    def __init__(self, chronicles: Sequence[Chronicle]) -> None:
        self.chronicles = tuple(chronicles)
        self.recognisers: list[PatternRecogniser | CountingRecogniser] = [
            PatternRecogniser(c) if c.patterns else CountingRecogniser(c) for c in self.chronicles
        ]
        self.now = -math.inf

    def live(self) -> int:
        """Partial instances (and counted occurrences) alive: each is within its window."""
        return sum(r.live() for r in self.recognisers)

    def reset(self) -> None:
        for r in self.recognisers:
            r.reset()
        self.now = -math.inf

    def advance(self, now: float, events: Sequence[TimedEvent]) -> tuple[Recognition, ...]:
        """Feed the events of the tick at ``now`` (their times must be ``now``); the chronicles recognised."""
        if now < self.now:
            raise ValueError(f"time goes back: {now} after {self.now}")
        self.now = now
        out: list[Recognition] = []
        for chronicle, r in zip(self.chronicles, self.recognisers, strict=True):
            recognised = False
            for e in events:
                if r.feed(e):
                    recognised = True
                    break
            if isinstance(r, CountingRecogniser):
                recognised = r.close(now)
            else:
                r.close(now)
            if recognised:
                r.reset()
                out.append(Recognition(chronicle.name, now, chronicle.direction, chronicle.emitted_text()))
        return tuple(out)
