"""ZenoTravel-MMA problems and plans (thesis §7.2) on the shipped ``zenotravel`` domain.

What is generated, for ``size`` = P passengers and a seed (§7.2: 4–13
passengers, 4–10 cities, plans of 18–44 steps; here 4–12 passengers give
plans of 12–39 steps):

* **Map.** 4–10 cities ``c1..`` (drawn; from 22 passengers on, 4–P/2)
  scattered in a 1500 × 1500 square; every ordered pair of distinct cities
  has its rounded Euclidean ``distance`` (at least 100).
* **Objects.** P persons ``p1..``, each from a random city to a different
  one; 1 + [P ≥ 7] + [P ≥ 20] + [P ≥ 40] aircraft ``f1..`` on random cities.
  Each aircraft has ``cruise-burn`` 3–5, ``zoom-burn`` 2–4 more,
  ``inv-cruise-speed`` 10–14, ``inv-zoom-speed`` 3–5 less, a ``capacity``
  of 1.1–2.2 times the fuel of its longest zoom, and starts with 40–100 %
  of it. ``zoom-limit`` is left undefined (no action reads it).
* **Plan** (built, no planner). Each person goes to the aircraft that starts
  nearest to them. For each aircraft in turn: in the city where it is, the
  persons destined there ``debark`` and those waiting there ``board``; it
  then flies to the nearest city where someone aboard is going or someone
  assigned to it waits. Before a flight the fuel cannot pay for (in the
  flight's modality), the aircraft ``refuel``s. Modalities: each flight
  ``cruise`` (60 %) or ``zoom``; each boarding and debarking ``normal``
  (80 %) or ``express``.
* **Numeric goals** (§7.2 "strictness of the constraints"): ``(< (time-spent)
  Bt)``, ``(< (total-fuel-used) Bf)`` and ``(> (fuel a) Ba)`` for every
  aircraft that flies; for ``hard=True`` also ``(< (cost) Bc)`` (express
  boarding is rationed). Besides the plan the generator draws a *witness*:
  the plan with some modalities changed (each step with a probability drawn
  in [0.15, 0.5]) that has the fuel for every flight (refuellings stay where
  the plan has them) and is better than the plan on time, fuel used or some
  fuel left. Each bound lies a fraction ``u`` (the tightness) of the way
  from the plan's predicted value to the witness's: for 0 < u < 1 the plan
  misses it and the witness meets it (the plan is **partially valid at step
  0** and ``Generated.witness_text`` is a reconfiguration); a goal on which
  the witness is no better is left slack for both — for the hard cost goal
  only just, so that the witness's express steps are all the cost allows.
  ``u`` is drawn per goal in [0.2, 0.95], or with probability 0.1 (hard:
  0.35) in [1, 2.5], past the witness: then a reconfiguration may or may not
  exist (time pulls against both fuel goals, and a zoom may leave too little
  fuel for a later flight). A ``tightness`` given is used for every goal
  (``<= 0``: the plan is valid).

The stages, in the order they draw from the case's random generator (which
fixes the text): :func:`_draw_world` (cities, aircraft, persons),
:func:`_build_plan` (:func:`_fly_aircraft` for each aircraft in turn), then,
from the witness's own generator, :func:`_draw_witness` and
:func:`_draw_goals`; :func:`_values` is the action model both are judged by
and :func:`_problem` writes the text.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from flexrr.generate._base import (
    Case,
    Generated,
    Goal,
    PlanBuilder,
    Step,
    Target,
    assign,
    draw_better_witness,
    euclid,
    num,
    numbered,
    problem_document,
    scatter,
    set_bounds,
    symmetric_init,
    tightness_notes,
    toward_witness,
    typed_objects,
)

DOMAIN = "zenotravel"

#: §7.2: 9 sizes (passengers) × 9 seeds = 81 cases.
COMPETENCE_SIZES = tuple(range(4, 13))
#: Plans of about 100, 150 and 200 steps.
EXTENDED_SIZES = (34, 52, 70)

BOARD = {"normal": (240, 1), "express": (120, 4)}  # time, cost
REFUEL_TIME = 900


def _aircraft_count(passengers: int) -> int:
    return 1 + (passengers >= 7) + (passengers >= 20) + (passengers >= 40)


@dataclass(frozen=True, slots=True)
class _Aircraft:
    """One aircraft: where it starts and its numbers (burn per distance, inverse speeds, fuel)."""

    at: int
    cruise_burn: int
    zoom_burn: int
    inv_cruise: int
    inv_zoom: int
    capacity: int
    fuel0: int

    def burn(self, modality: str | None, distance: int) -> int:
        return distance * (self.cruise_burn if modality == "cruise" else self.zoom_burn)

    def flight_time(self, modality: str | None, distance: int) -> int:
        return distance * (self.inv_cruise if modality == "cruise" else self.inv_zoom)


@dataclass(frozen=True, slots=True)
class _World:
    """The cities and their distances, the aircraft, and each person's origin and destination."""

    cities: tuple[str, ...]
    dist: tuple[tuple[int, ...], ...]
    planes: tuple[_Aircraft, ...]
    origin: tuple[int, ...]
    dest: tuple[int, ...]


def _draw_world(rng: random.Random, n_persons: int) -> _World:
    n_cities = rng.randint(4, max(10, n_persons // 2))
    n_planes = _aircraft_count(n_persons)
    points = scatter(rng, n_cities, 1500)
    dist = tuple(tuple(max(100, round(euclid(a, b))) for b in points) for a in points)
    longest = max(dist[i][j] for i in range(n_cities) for j in range(n_cities) if i != j)
    cruise_burn = [rng.randint(3, 5) for _ in range(n_planes)]
    zoom_burn = [b + rng.randint(2, 4) for b in cruise_burn]
    inv_cruise = [rng.randint(10, 14) for _ in range(n_planes)]
    inv_zoom = [s - rng.randint(3, 5) for s in inv_cruise]
    capacity = [100 * math.ceil(z * longest * rng.uniform(1.1, 2.2) / 100) for z in zoom_burn]
    fuel0 = [100 * round(c * rng.uniform(0.4, 1.0) / 100) for c in capacity]
    plane_at = [rng.randrange(n_cities) for _ in range(n_planes)]
    numbers = zip(plane_at, cruise_burn, zoom_burn, inv_cruise, inv_zoom, capacity, fuel0, strict=True)
    planes = tuple(_Aircraft(*row) for row in numbers)
    origin = tuple(rng.randrange(n_cities) for _ in range(n_persons))
    dest = tuple(rng.choice([c for c in range(n_cities) if c != o]) for o in origin)
    return _World(tuple(numbered("c", n_cities)), dist, planes, origin, dest)


@dataclass(frozen=True, slots=True)
class _Move:
    """What a plan step is for the model: a boarding or debarking, a refuelling, or a flight of ``distance``."""

    kind: str  # "board", "refuel" or "fly"
    aircraft: int = -1
    distance: int = 0


class _Plan(PlanBuilder[_Move]):
    """The plan being built: its steps and what each is for the action model (:func:`_values`)."""

    def board(self, rng: random.Random, verb: str, action: str) -> None:
        """A ``board`` or ``debark`` step (``action`` its arguments), ``normal`` (80 %) or ``express``."""
        modality = "normal" if rng.random() < 0.8 else "express"
        self.add(Step(f"({verb} {action})", modality, ("normal", "express")), _Move("board"))


def _fly_aircraft(rng: random.Random, world: _World, plan: _Plan, a: int, persons: list[int]) -> None:
    """Aircraft ``a`` carries ``persons``: debark and board where it is, fly to the nearest stop, refuel when short."""
    craft, plane, cities, dist = world.planes[a], f"f{a + 1}", world.cities, world.dist
    here, fuel = craft.at, float(craft.fuel0)
    aboard: list[int] = []
    waiting = sorted(persons)
    while True:
        for p in [p for p in aboard if world.dest[p] == here]:
            plan.board(rng, "debark", f"p{p + 1} {plane} {cities[here]}")
            aboard.remove(p)
        for p in [p for p in waiting if world.origin[p] == here]:
            plan.board(rng, "board", f"p{p + 1} {plane} {cities[here]}")
            waiting.remove(p)
            aboard.append(p)
        if not aboard and not waiting:
            return
        stops = {world.dest[p] for p in aboard} | {world.origin[p] for p in waiting}
        to = min(stops, key=lambda c: (dist[here][c], c))
        modality = "cruise" if rng.random() < 0.6 else "zoom"
        burn = craft.burn(modality, dist[here][to])
        if fuel < burn:
            plan.add(Step(f"(refuel {plane} {cities[here]})"), _Move("refuel", a))
            fuel = float(craft.capacity)
        step = Step(f"(fly {plane} {cities[here]} {cities[to]})", modality, ("cruise", "zoom"))
        plan.add(step, _Move("fly", a, dist[here][to]))
        fuel -= burn
        here = to


def _build_plan(rng: random.Random, world: _World) -> _Plan:
    """Each person to the aircraft that starts nearest to them; then each aircraft's flights in turn."""

    def distance(a: int, p: int) -> int:
        at = world.planes[a].at
        return world.dist[at][world.origin[p]] if at != world.origin[p] else 0

    plan = _Plan()
    for a, persons in enumerate(assign(len(world.origin), len(world.planes), distance)):
        if persons:
            _fly_aircraft(rng, world, plan, a, persons)
    return plan


@dataclass(frozen=True, slots=True)
class _Outcome:
    """What a modality assignment of the plan gives: the goals' fluents, and whether every flight had the fuel."""

    time: float  # time-spent
    used: float  # total-fuel-used
    left: dict[int, float]  # fuel left, per aircraft that flies
    cost: int
    ok: bool


def _values(world: _World, plan: _Plan, modalities: list[str | None]) -> _Outcome:
    """The action model, step by step (refuelling needs a tank not full; a flight needs the fuel it burns)."""
    time, used, cost, ok = 0.0, 0.0, 0, True
    fuel = {a: float(craft.fuel0) for a, craft in enumerate(world.planes)}
    flown: set[int] = set()
    for move, m in zip(plan.model, modalities, strict=True):
        if move.kind == "board":
            assert m is not None
            time += BOARD[m][0]
            cost += BOARD[m][1]
            continue
        craft = world.planes[move.aircraft]
        if move.kind == "refuel":
            ok = ok and fuel[move.aircraft] < craft.capacity
            fuel[move.aircraft] = float(craft.capacity)
            time += REFUEL_TIME
            continue
        burn = craft.burn(m, move.distance)
        ok = ok and fuel[move.aircraft] >= burn
        fuel[move.aircraft] -= burn
        used += burn
        time += craft.flight_time(m, move.distance)
        flown.add(move.aircraft)
    return _Outcome(time, used, {a: fuel[a] for a in sorted(flown)}, cost, ok)


def _draw_witness(rng: random.Random, world: _World, plan: _Plan, own: _Outcome) -> list[str | None]:
    """The plan with other modalities that has the fuel for its flights and is better than the plan somewhere."""

    def better(witness: list[str | None]) -> bool:
        w = _values(world, plan, witness)
        return w.ok and (
            w.time < own.time - 0.05
            or w.used < own.used - 0.05
            or any(w.left[a] > own.left[a] + 0.05 for a in own.left)
        )

    witness = draw_better_witness(rng, plan.steps, better, tries=1000)
    if witness is None:  # pragma: no cover - every boarding made express is such a witness
        witness = [
            ("express" if mv.kind == "board" else s.modality)
            for mv, s in zip(plan.model, plan.steps, strict=True)
        ]
    return witness


def _draw_goals(
    rng: random.Random, own: _Outcome, witness: _Outcome, hard: bool, tightness: float | None
) -> list[Goal]:
    """Time, fuel used, fuel left per aircraft (hard: cost), each a tightness of the way toward the witness."""
    targets = [
        Target("time", "(time-spent)", own.time, witness.time, upper=True),
        Target("total-fuel-used", "(total-fuel-used)", own.used, witness.used, upper=True),
    ]
    targets += [
        Target(f"fuel f{a + 1}", f"(fuel f{a + 1})", own.left[a], witness.left[a], upper=False)
        for a in own.left
    ]
    if hard:
        targets.append(Target("cost", "(cost)", own.cost, witness.cost, upper=True))
    return set_bounds(targets, toward_witness(rng, tightness, hard))


def _init(world: _World) -> list[str]:
    cities, n = world.cities, len(world.cities)
    init = [f"(located f{a + 1} {cities[craft.at]})" for a, craft in enumerate(world.planes)]
    init += [f"(located p{p + 1} {cities[at]})" for p, at in enumerate(world.origin)]
    distance = {(i, j): world.dist[i][j] for i in range(n) for j in range(i + 1, n)}
    init += symmetric_init(cities, distance, None, [("distance", distance)])
    for a, craft in enumerate(world.planes):
        f = f"f{a + 1}"
        init.append(f"(= (fuel {f}) {craft.fuel0}) (= (capacity {f}) {craft.capacity}) (= (onboard {f}) 0)")
        init.append(f"(= (cruise-burn {f}) {craft.cruise_burn}) (= (zoom-burn {f}) {craft.zoom_burn})")
        init.append(
            f"(= (inv-cruise-speed {f}) {craft.inv_cruise}) (= (inv-zoom-speed {f}) {craft.inv_zoom})"
        )
    return [*init, "(= (total-fuel-used) 0)", "(= (time-spent) 0)", "(= (cost) 0)"]


def _problem(case: Case, world: _World, own: _Outcome, goals: list[Goal]) -> str:
    n_persons, n_cities, n_planes = len(world.origin), len(world.cities), len(world.planes)
    left = "".join(f", fuel f{a + 1} {num(round(v, 4))}" for a, v in own.left.items())
    comments = (
        case.generated_by(f"{n_persons} passenger(s), {n_cities} cities, {n_planes} aircraft"),
        f"; The plan predicts time-spent {num(round(own.time, 4))}, total-fuel-used {num(round(own.used, 4))}"
        f"{left}, cost {own.cost}.\n",
        f"; Tightness (of the way to the witness): {tightness_notes(goals)}.\n",
    )
    objects = typed_objects(
        [
            (numbered("f", n_planes), "aircraft"),
            (numbered("p", n_persons), "person"),
            (world.cities, "city"),
        ]
    )
    located = [f"(located p{p + 1} {world.cities[d]})" for p, d in enumerate(world.dest)]
    text_goals = located + [g.text for g in goals]
    return problem_document(comments, case.name, "zeno-travel", objects, _init(world), text_goals)


def generate(size: int, seed: int, *, hard: bool = False, tightness: float | None = None) -> Generated:
    """A ZenoTravel problem with ``size`` passengers and its plan (see the module's docstring)."""
    case = Case.checked(DOMAIN, size, seed, hard, least=1, counted="passengers")
    rng = case.rng()
    world = _draw_world(rng, size)
    plan = _build_plan(rng, world)
    own = _values(world, plan, [s.modality for s in plan.steps])
    assert own.ok  # the plan refuels before every flight it could not pay for
    wrng = case.rng("witness")
    witness = _draw_witness(wrng, world, plan, own)
    theirs = _values(world, plan, witness)
    goals = _draw_goals(wrng, own, theirs, hard, tightness)
    kept = witness if theirs.ok and all(g.reference_meets for g in goals) else None
    return case.result(_problem(case, world, own, goals), plan.steps, witness=kept)
