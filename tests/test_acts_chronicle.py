"""The Temporal Reasoner of ActS against the thesis' chronicles (Figs. 9.3, 9.4) and a brute-force search."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

from hypothesis import given, settings
from hypothesis import strategies as st

from flexrr.acts.chronicle import PatternRecogniser, TemporalReasoner, minimal_network
from flexrr.acts.interpret import TimedEvent
from flexrr.acts.knowledge import Chronicle, Difference, Direction, EventTerm, Occurs, Pattern, load_knowledge

MEDIUM = EventTerm("medium-hazard", ("pitch", "roll"))
SEVERE = EventTerm("severe-hazard", ("pitch", "roll"))
CALM = EventTerm("no-hazard", ("pitch", "roll"))
NAMES = (MEDIUM, SEVERE, CALM)

KB = load_knowledge("rover")
HAZARDOUS = next(c for c in KB.action("drive").chronicles if c.name == "hazardous-terrain")
PLAIN = next(c for c in KB.action("drive").chronicles if c.name == "plain-terrain")
W1 = KB.constants["W1"]

Stream = Sequence[tuple[float, Sequence[EventTerm]]]


def run(chronicles: Sequence[Chronicle], stream: Stream) -> list[tuple[str, float]]:
    reasoner = TemporalReasoner(chronicles)
    out = []
    for t, names in stream:
        for r in reasoner.advance(t, [TimedEvent(n, t) for n in names]):
            out.append((r.chronicle, r.time))
    return out


def brute_force(chronicle: Chronicle, stream: Stream) -> list[float]:
    """Times at which ``chronicle`` is recognised, by the definition in flexrr.acts.chronicle."""
    since = -math.inf
    seen: list[tuple[float, EventTerm]] = []
    out = []
    for t, names in stream:
        seen.extend((t, n) for n in names)
        pool = [(i, when, n) for i, (when, n) in enumerate(seen) if when > since]
        if _matches(chronicle, pool, t):
            out.append(t)
            since = t
    return out


def _matches(chronicle: Chronicle, pool: list[tuple[int, float, EventTerm]], now: float) -> bool:
    if chronicle.occurs:
        return all(
            sum(1 for _, when, n in pool if n == o.event and when >= now - o.window) >= o.minimum
            for o in chronicle.occurs
        )
    choices = [[(i, when) for i, when, n in pool if n == p.event] for p in chronicle.patterns]
    for combo in itertools.product(*choices):
        if len({i for i, _ in combo}) < len(combo):
            continue
        times = tuple(when for _, when in combo)
        if all(c.holds(times) for c in chronicle.constraints):
            return True
    return False


def fig93(*stream: tuple[float, Sequence[EventTerm]]) -> list[tuple[str, float]]:
    return run([HAZARDOUS], stream)


def test_fig_9_3_recognised_exactly_when_its_constraints_hold() -> None:
    assert fig93((0, [MEDIUM]), (2, [MEDIUM]), (4, [SEVERE])) == [("hazardous-terrain", 4)]
    # t2 - t1 < W1 fails (W1 = 6): the two mediums are too far apart
    assert fig93((0, [MEDIUM]), (6, [MEDIUM]), (7, [SEVERE])) == []
    # t3 - t2 < W1 fails
    assert fig93((0, [MEDIUM]), (1, [MEDIUM]), (7, [SEVERE])) == []
    # the order t1 < t2 < t3 matters: a severe before the mediums is no match
    assert fig93((0, [SEVERE]), (1, [MEDIUM]), (2, [MEDIUM])) == []
    # two events at one time cannot be t1 < t2
    assert fig93((0, [MEDIUM, MEDIUM]), (1, [SEVERE])) == []
    # a later medium pair still matches when the first one expired
    assert fig93((0, [MEDIUM]), (7, [MEDIUM]), (8, [MEDIUM]), (9, [SEVERE])) == [("hazardous-terrain", 9)]


def test_fig_9_4_counts_occurrences_in_its_window() -> None:
    n, w = int(KB.constants["N"]), KB.constants["W"]
    calm_every_second = [(float(t), [CALM]) for t in range(n)]
    assert run([PLAIN], calm_every_second) == [("plain-terrain", n - 1)]
    # one calm sample short within the window: nothing
    assert run([PLAIN], calm_every_second[:-1]) == []
    # spread so that no window of W seconds holds N of them
    spread = [(t * (w / (n - 1)) * 1.01, [CALM]) for t in range(n)]
    assert run([PLAIN], spread) == []
    # after a recognition the count starts again
    assert run([PLAIN], [(float(t), [CALM]) for t in range(2 * n)]) == [
        ("plain-terrain", n - 1),
        ("plain-terrain", 2 * n - 1),
    ]


def test_several_chronicles_at_once() -> None:
    n = int(KB.constants["N"])
    stream: list[tuple[float, list[EventTerm]]] = [(float(t), [CALM]) for t in range(n - 1)]
    stream += [(float(n - 1), [CALM, MEDIUM]), (float(n), [MEDIUM]), (float(n + 1), [SEVERE])]
    assert run([HAZARDOUS, PLAIN], stream) == [("plain-terrain", n - 1), ("hazardous-terrain", n + 1)]
    # both in one tick, in the order of the knowledge base
    stream = [(float(t), [CALM]) for t in range(n - 3)]
    stream += [(float(n - 3), [CALM, MEDIUM]), (float(n - 2), [CALM, MEDIUM]), (float(n - 1), [CALM, SEVERE])]
    assert run([HAZARDOUS, PLAIN], stream) == [("hazardous-terrain", n - 1), ("plain-terrain", n - 1)]


def test_no_instance_outlives_its_window() -> None:
    reasoner = TemporalReasoner([HAZARDOUS])
    reasoner.advance(0.0, [TimedEvent(MEDIUM, 0.0)])
    assert reasoner.live() == 1  # t1 = 0, waiting for t2 < 0 + W1
    t = 1.0
    while t < W1:
        reasoner.advance(t, [])
        assert reasoner.live() == 1, t
        t += 1.0
    reasoner.advance(W1, [])  # t2 - t1 < W1 can no longer hold
    assert reasoner.live() == 0
    # a medium pair waits for the severe until W1 after the second medium, not longer
    reasoner.advance(10.0, [TimedEvent(MEDIUM, 10.0)])
    reasoner.advance(12.0, [TimedEvent(MEDIUM, 12.0)])
    assert reasoner.live() == 3  # {t1=10}, {t1=12}, {t1=10, t2=12}
    reasoner.advance(16.0, [])
    assert reasoner.live() == 2  # {t1=10} expired at 16
    reasoner.advance(17.9, [])
    assert reasoner.live() == 2
    reasoner.advance(18.0, [])
    assert reasoner.live() == 0
    counting = TemporalReasoner([PLAIN])
    counting.advance(0.0, [TimedEvent(CALM, 0.0)])
    assert counting.live() == 1
    counting.advance(PLAIN.occurs[0].window + 0.5, [])
    assert counting.live() == 0


def test_minimal_network_detects_contradictions() -> None:
    # t1 < t2 and t2 < t1
    assert minimal_network(2, [Difference(0, 1, 0.0, True), Difference(1, 0, 0.0, True)]) is None
    # t2 - t1 <= 3 and t2 - t1 >= 3 is t2 = t1 + 3
    d = minimal_network(2, [Difference(0, 1, 3.0, False), Difference(1, 0, -3.0, False)])
    assert d is not None and d[0][1] == (3.0, False) and d[1][0] == (-3.0, False)
    # derived bound: t3 - t1 < 10 from two steps of < 5
    d = minimal_network(3, [Difference(0, 1, 5.0, True), Difference(1, 2, 5.0, True)])
    assert d is not None and d[0][2] == (10.0, True)


# --- property test against the brute force ---------------------------------

times = st.lists(st.sampled_from([0.5, 1.0, 1.0, 1.0, 2.0, 3.5]), min_size=1, max_size=14)


@st.composite
def streams(draw: st.DrawFn) -> list[tuple[float, list[EventTerm]]]:
    gaps = draw(times)
    out = []
    t = 0.0
    for gap in gaps:
        names = draw(st.lists(st.sampled_from(NAMES), max_size=2))
        out.append((t, names))
        t += gap
    return out


@st.composite
def pattern_chronicles(draw: st.DrawFn) -> Chronicle:
    n = draw(st.integers(2, 3))
    patterns = tuple(Pattern(draw(st.sampled_from(NAMES[:2])), f"t{k}") for k in range(n))
    constraints = []
    for _ in range(draw(st.integers(1, 4))):
        i, j = draw(st.sampled_from([(a, b) for a in range(n) for b in range(n) if a != b]))
        bound = draw(st.sampled_from([-2.0, -1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 5.0]))
        constraints.append(Difference(i, j, bound, draw(st.booleans())))
    return Chronicle("random", Direction.SLOW_DOWN, patterns, tuple(constraints))


@settings(max_examples=150, deadline=None)
@given(streams())
def test_thesis_chronicles_match_the_brute_force(stream: list[tuple[float, list[EventTerm]]]) -> None:
    for chronicle in (HAZARDOUS, PLAIN):
        assert [t for _, t in run([chronicle], stream)] == brute_force(chronicle, stream)


@settings(max_examples=200, deadline=None)
@given(pattern_chronicles(), streams())
def test_random_chronicles_match_the_brute_force(
    chronicle: Chronicle, stream: list[tuple[float, list[EventTerm]]]
) -> None:
    if minimal_network(len(chronicle.patterns), chronicle.constraints) is None:
        return
    reasoner = TemporalReasoner([chronicle])
    got = []
    for t, names in stream:
        got += [r.time for r in reasoner.advance(t, [TimedEvent(n, t) for n in names])]
        recogniser = reasoner.recognisers[0]
        assert isinstance(recogniser, PatternRecogniser)
        for _, deadline in recogniser.instances:  # every live instance can still complete
            assert deadline > t
    assert got == brute_force(chronicle, stream)


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 4), st.sampled_from([0.0, 1.0, 2.5, 4.0]), streams())
def test_counting_chronicles_match_the_brute_force(
    minimum: int, window: float, stream: list[tuple[float, list[EventTerm]]]
) -> None:
    chronicle = Chronicle("count", Direction.RESTORE_NOMINAL, occurs=(Occurs(minimum, MEDIUM, window),))
    assert [t for _, t in run([chronicle], stream)] == brute_force(chronicle, stream)
