"""The Active Controller of ActS (Alg. 12, §9.4.2): from recognised chronicles to at most one modality change.

The directions the recognised chronicles ask for give the candidates, in the
speed order of the knowledge base:

* ``slow-down``: every modality slower than the current one;
* ``speed-up``: every faster one;
* ``restore-nominal``: the nominal modality (the plan's) and those between it
  and the current one — nothing when already nominal.

Safety first: when chronicles ask for a slow-down and something else in the
same tick, the slow-down wins. ``most_suitable_mod`` then ranks the candidates
by the safe execution modalities of the current step (Def. 18, Alg. 9: two
ranks, safe first) and breaks ties with the heuristic:

* ``THESIS``: the order of the modalities in the MMA (§9.4.2, "at the moment");
* ``MOST_ROOM`` (domain independent, §9.4.2 future work): the modality that
  leaves the next kernel the most room, given as ``room(modality) -> float``;
* ``CLOSEST`` (domain dependent, §9.4.2 future work): the one closest in speed
  to the current modality.

Remaining ties fall back on the MMA order. One change per tick, never more.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from enum import Enum

from flexrr.acts.knowledge import ActionKnowledge, Direction


class Heuristic(Enum):
    """How the Active Controller breaks ties among equally safe candidates (§9.4.2)."""

    THESIS = "thesis"
    MOST_ROOM = "most-room"
    CLOSEST = "closest"


class ActiveController:
    """``Active-Controller`` of Alg. 12 for one action: picks the next modality, or none."""

    def __init__(
        self,
        knowledge: ActionKnowledge,
        modalities: Sequence[str],
        heuristic: Heuristic = Heuristic.THESIS,
        room: Callable[[str], float] | None = None,
    ) -> None:
        """``modalities``: the action's modalities in the order of the MMA; each needs a speed in ``knowledge``."""
        if not modalities:
            raise ValueError("the action has no modality")
        speeds: dict[str, float] = {}
        for m in modalities:
            setting = knowledge.modality(m)
            if setting is None:
                raise ValueError(f"the knowledge base gives no speed for modality {m} of {knowledge.name}")
            speeds[m] = setting.speed
        if heuristic is Heuristic.MOST_ROOM and room is None:
            raise ValueError("the most-room heuristic needs a room(modality) function")
        self.order = tuple(modalities)
        self.speeds = speeds
        self.heuristic = heuristic
        self.room = room

    def candidates(self, current: str, nominal: str, direction: Direction) -> list[str]:
        """The modalities that move from ``current`` the way ``direction`` asks (MMA order)."""
        here = self.speeds[current]
        if direction is Direction.SLOW_DOWN:
            return [m for m in self.order if self.speeds[m] < here]
        if direction is Direction.SPEED_UP:
            return [m for m in self.order if self.speeds[m] > here]
        goal = self.speeds[nominal]
        low, high = min(here, goal), max(here, goal)
        return [m for m in self.order if m != current and low <= self.speeds[m] <= high]

    def choose(
        self,
        current: str,
        nominal: str,
        directions: Iterable[Direction],
        safe: Callable[[], Sequence[str]] | None = None,
    ) -> str | None:
        """The modality to switch to (``most_suitable_mod``), or None to stay; ``safe`` is called only if needed."""
        asked = set(directions)
        if not asked:
            return None
        if Direction.SLOW_DOWN in asked:
            wanted = self.candidates(current, nominal, Direction.SLOW_DOWN)
        else:
            wanted = []
            for d in (Direction.RESTORE_NOMINAL, Direction.SPEED_UP):
                if d in asked:
                    wanted += [m for m in self.candidates(current, nominal, d) if m not in wanted]
        if not wanted:
            return None
        safe_set = frozenset(safe()) if safe is not None else frozenset(wanted)
        return min(wanted, key=lambda m: self._rank(m, current, safe_set))

    def _rank(self, m: str, current: str, safe_set: frozenset[str]) -> tuple[int, float, int]:
        if self.heuristic is Heuristic.MOST_ROOM:
            assert self.room is not None
            tie = -self.room(m)
        elif self.heuristic is Heuristic.CLOSEST:
            tie = abs(self.speeds[m] - self.speeds[current])
        else:
            tie = 0.0
        return (0 if m in safe_set else 1, tie, self.order.index(m))
