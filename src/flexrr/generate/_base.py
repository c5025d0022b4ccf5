"""What every generator shares: the result type, seeded randomness, maps, shortest paths, bounds.

Nothing here knows a domain. :func:`bound` implements the one rule all
three generators follow: a numeric goal is set from the value the generated
plan itself reaches (computed from the action model while the plan is
built) and a *reference* value that is better — the same plan without its
final communication for the rover (App. B.1), a *witness* (the plan with
other modalities that the generator knows to be valid) for DriverLog and
ZenoTravel — at a fraction ``u``, the *tightness*, of the way between them:

* ``0 < u < 1`` — the plan misses the bound (it is partially valid) and the
  reference meets it (for a witness: a reconfiguration exists);
* ``u >= 1`` — the bound is at or beyond the reference: the witness fails
  too, and a reconfiguration may or may not exist;
* ``u <= 0`` — the bound leaves the plan (and the reference) slack.

Bounds are rounded to two decimals without changing that classification.
"""

from __future__ import annotations

import heapq
import math
import random
from collections.abc import Iterable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Generated:
    """A generated problem and its plan, as text, ready to be written or parsed.

    ``domain`` is the shipped domain's folder name (``flexrr.domains.resolve_domain``
    turns it into the path of its ``domain.pddl``); ``name`` is the problem's
    name and the stem :func:`flexrr.generate.write` uses for the files.
    ``witness_text``, when the generator knows one, is the same plan with
    other modalities that meets every goal from the initial state: proof that
    a reconfiguration at step 0 exists (it is not written by ``write``).
    """

    name: str
    domain: str
    problem_text: str
    plan_text: str
    size: int
    seed: int
    hard: bool = False
    witness_text: str | None = None

    @property
    def plan_length(self) -> int:
        """Number of steps in the plan (comment and blank lines do not count)."""
        return sum(1 for line in self.plan_text.splitlines() if line.split(";", 1)[0].strip())


def rng_for(domain: str, size: int, seed: int, part: str = "") -> random.Random:
    """A private generator for one case; a string seed is hashed the same way on every run."""
    return random.Random(f"flexrr.generate/{domain}/{size}/{seed}/{part}")


def case_name(domain: str, size: int, seed: int, hard: bool) -> str:
    return f"{domain}{'-hard' if hard else ''}-n{size}-s{seed}"


# -- numbers -------------------------------------------------------------------------------


def num(value: float) -> str:
    """A number as PDDL text: integers without a decimal point, others with at most 4 decimals."""
    if abs(value - round(value)) < 1e-9:
        return str(round(value))
    text = f"{value:.4f}".rstrip("0").rstrip(".")
    return text if text not in ("", "-0") else "0"


def floor2(value: float) -> float:
    return math.floor(value * 100 + 1e-7) / 100


def ceil2(value: float) -> float:
    return math.ceil(value * 100 - 1e-7) / 100


def bound(value: float, reference: float, u: float, *, upper: bool) -> float:
    """The bound of a goal ``(< fluent B)`` (``upper``) or ``(> fluent B)`` on a fluent the plan ends at ``value``.

    ``reference`` is a value better than the plan's (lower for an upper bound);
    the bound is a fraction ``u`` of the way from ``value`` to it. For
    0 < u < 1 it lies strictly between the two (at least 0.01 from each, when
    they are 0.05 or more apart); for u >= 1 at or beyond the reference. When
    ``u <= 0`` or the reference is no better, the bound is slack for both,
    by ``-u`` times their distance and at least 1 % of the value.
    """
    sign = 1.0 if upper else -1.0
    gap = sign * (value - reference)  # how much better the reference is
    if u > 0 and gap >= 0.05:
        target = value - sign * u * gap
        if upper:
            inner_low, inner_high = ceil2(reference + 0.01), floor2(value - 0.01)
            b = min(round(target, 2), inner_high)
            return max(b, inner_low) if u < 1 else b
        inner_low, inner_high = ceil2(value + 0.01), floor2(reference - 0.01)
        b = max(round(target, 2), inner_low)
        return min(b, inner_high) if u < 1 else b
    slack = max(-u * abs(gap), 0.01 * max(1.0, abs(value)), 0.05)
    if upper:
        return ceil2(max(value, reference) + slack)
    return floor2(min(value, reference) - slack)


def draw_tightness(rng: random.Random, tightness: float | None, low: float, high: float) -> float:
    """The given tightness, or one drawn uniformly from [low, high] (the per-case strictness)."""
    return tightness if tightness is not None else rng.uniform(low, high)


def draw_toward(rng: random.Random, tightness: float | None, beyond: float) -> float:
    """The given tightness, or one drawn for a witness: in [0.2, 0.95], or with probability ``beyond`` in [1, 2.5]."""
    if tightness is not None:
        return tightness
    return rng.uniform(1.0, 2.5) if rng.random() < beyond else rng.uniform(0.2, 0.95)


@dataclass(frozen=True, slots=True)
class Step:
    """One plan step while a plan is built: the action's text and the modality the plan gives it."""

    action: str  # "(drive r1 s1 s2)"
    modality: str | None = None  # None for a one-modality action (written without @)
    options: tuple[str, ...] = ()  # the modalities a witness may give it

    def text(self, modality: str | None = None) -> str:
        m = self.modality if modality is None else modality
        return self.action if m is None else f"{self.action} @{m}"


def plan_text(header: str, steps: Sequence[Step], modalities: Sequence[str | None] | None = None) -> str:
    ms = modalities if modalities is not None else [None] * len(steps)
    return f"; {header}\n" + "".join(s.text(m) + "\n" for s, m in zip(steps, ms, strict=True))


def problem_document(
    comments: Sequence[str], name: str, domain: str, objects: str, init: Sequence[str], goals: Sequence[str]
) -> str:
    """A generated problem's PDDL text: ``comments`` (each already starting with ``;``), then the problem."""
    return (
        "".join(comments) + f"(define (problem {name})\n"
        f"  (:domain {domain})\n"
        f"  (:objects {objects})\n"
        f"  (:init\n" + "".join(f"    {fact}\n" for fact in init) + "  )\n"
        "  (:goal (and\n" + "".join(f"    {g}\n" for g in goals) + "  )))\n"
    )


def draw_witness(rng: random.Random, steps: Sequence[Step], rate: float) -> list[str | None]:
    """Each step that has another option changes to a random one of them with probability ``rate``."""
    out: list[str | None] = []
    for s in steps:
        others = [o for o in s.options if o != s.modality]
        out.append(rng.choice(others) if others and rng.random() < rate else s.modality)
    return out


# -- maps ----------------------------------------------------------------------------------


Point = tuple[float, float]


def scatter(rng: random.Random, n: int, side: float) -> list[Point]:
    return [(rng.uniform(0, side), rng.uniform(0, side)) for _ in range(n)]


def euclid(a: Point, b: Point) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def connected_graph(
    rng: random.Random, points: Sequence[Point], extra: float, neighbours: int | None = None
) -> set[tuple[int, int]]:
    """Undirected edges ``(i, j)``, ``i < j``: a random tree, plus other pairs with probability ``extra``.

    The tree joins the points in a random order, each to the nearest point
    already joined, so that the map is connected and its roads are local.
    With ``neighbours`` = k, an extra pair must be among the k nearest
    points of one of its ends (large maps stay sparse and local).
    """
    n = len(points)
    order = list(range(n))
    rng.shuffle(order)
    edges: set[tuple[int, int]] = set()
    for k in range(1, n):
        i = order[k]
        j = min(order[:k], key=lambda o: (euclid(points[i], points[o]), o))
        edges.add((min(i, j), max(i, j)))
    near: list[set[int]] | None = None
    if neighbours is not None and neighbours < n - 1:
        near = [
            set(
                sorted((o for o in range(n) if o != i), key=lambda o: (euclid(points[i], points[o]), o))[
                    :neighbours
                ]
            )
            for i in range(n)
        ]
    for i in range(n):
        for j in range(i + 1, n):
            if (i, j) in edges or (near is not None and j not in near[i] and i not in near[j]):
                continue
            if rng.random() < extra:
                edges.add((i, j))
    return edges


def adjacency(
    n: int, edges: Iterable[tuple[int, int]], weight: dict[tuple[int, int], float]
) -> list[list[tuple[int, float]]]:
    adj: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for i, j in sorted(edges):
        adj[i].append((j, weight[(i, j)]))
        adj[j].append((i, weight[(i, j)]))
    return adj


def shortest_paths(adj: Sequence[Sequence[tuple[int, float]]], source: int) -> tuple[list[float], list[int]]:
    """Dijkstra from ``source``: distances and predecessors (-1: none).

    Of two paths of the same length the one with fewer edges wins, then the
    one found first (nodes are expanded in index order), so the result is
    deterministic.
    """
    dist = [math.inf] * len(adj)
    hops = [0] * len(adj)
    prev = [-1] * len(adj)
    dist[source] = 0.0
    queue: list[tuple[float, int, int]] = [(0.0, 0, source)]
    while queue:
        d, h, i = heapq.heappop(queue)
        if d > dist[i] or (d == dist[i] and h > hops[i]):
            continue
        for j, w in adj[i]:
            nd = d + w
            if nd < dist[j] - 1e-9 or (abs(nd - dist[j]) <= 1e-9 and h + 1 < hops[j]):
                dist[j] = nd
                hops[j] = h + 1
                prev[j] = i
                heapq.heappush(queue, (nd, h + 1, j))
    return dist, prev


def path_to(prev: Sequence[int], source: int, target: int) -> list[int]:
    """The nodes after ``source`` on the way to ``target`` (empty when they are the same)."""
    nodes: list[int] = []
    node = target
    while node != source:
        nodes.append(node)
        node = prev[node]
        if node < 0:
            raise ValueError("target not reachable")
    return nodes[::-1]


def nearest(dist: Sequence[float], candidates: Iterable[int]) -> int:
    return min(candidates, key=lambda c: (dist[c], c))
