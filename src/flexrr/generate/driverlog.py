"""DriverLog-MMA problems and plans (thesis App. B.2, §7.2, §7.3) on the shipped ``driverlog`` domain.

What is generated, for ``size`` = N locations and a seed:

* **Map.** N locations ``s1..sN`` scattered in a square whose side grows
  with √N. Two random connected graphs over them (a random tree joining
  each location to the nearest one already joined, plus random extra pairs):
  ``link`` (roads, extra pairs with a probability drawn in [0.2, 0.5]) and
  ``path`` (footpaths, [0.1, 0.3]), both ways. ``time-to-drive-normal`` is
  the rounded distance / 2 (at least 2), ``time-to-drive-fast`` 50–75 % of
  it, ``time-to-walk`` 2–3 times the normal drive.
* **Objects.** max(1, ⌊N/2⌋) packages ``o1..`` (App. B.2), each from a
  random location to a different random one; 1 + ⌊N/12⌋ trucks ``t1..``
  (empty, no driver aboard) and as many drivers ``d1..``, all on random
  locations. Each truck has a capacity of 2–4, ``fuel-per-minute-normal``
  1–3 and ``fuel-per-minute-fast`` 2–4 more (for the empty truck; the
  domain adds the load's triangular number to both).
* **Plan** (built, no planner). Each package goes to the truck whose start
  is nearest to it by road. For each truck in turn: its driver walks to it
  along the quickest footpaths; then, repeatedly, at the truck's location
  the driver gets off (the shipped domain, like the thesis', loads and
  unloads only an ``empty`` truck), unloads what is destined there, loads
  what waits there (up to the capacity) and boards again; the truck is
  driven along the quickest roads to the nearest location where something
  is to be delivered or (with room left) collected. Modalities: each drive
  ``normal`` (60 %) or ``fast``; each load ``normal`` (70 %) when the
  domain allows it (``load < capacity/2``), else ``safe``. Plans have about
  4·N steps (5–28 for N = 2–6, ~75 for N = 17).
* **Numeric goals**: ``(< (time-spent) Bt)`` and ``(< (fuel-used) Bf)``.
  Besides the plan, the generator draws a *witness*: the same plan with
  some modalities changed (each drive or load with a probability drawn in
  [0.15, 0.5], loads only to a modality the domain allows there), redrawn
  until it is quicker or more frugal than the plan. Both assignments' time
  and fuel are computed from the model (loading changes the fuel rates by
  the load, which no modality changes, so every step's cost is fixed).
  Each bound lies a fraction ``u`` (the tightness) of the way from the
  plan's value to the witness's: for 0 < u < 1 the plan misses it and the
  witness meets it — the plan is **partially valid at step 0** and a
  reconfiguration is known to exist (``Generated.witness_text``); a goal on
  which the witness is no better than the plan is left slack for both. ``u``
  is drawn per goal in [0.2, 0.95], or with probability 0.1 (hard: 0.35) in
  [1, 2.5] — past the witness, where a reconfiguration may or may not exist
  (time and fuel pull in opposite directions: fast drives are quicker and,
  on a lightly loaded truck, burn more) — or is the ``tightness`` given
  (``<= 0``: the plan is valid).
* **Hard**: the same map, objects, plan and witness; more goals past the
  witness.
* **Plan length vs App. B.2.** The shipped domain (like App. C.3) loads and
  unloads only an ``empty`` truck, so each stop costs a ``disembarktruck``
  and a ``boardtruck``: plans are about 4·N steps, twice what the thesis'
  75 steps at N = 30 suggest (IPC DriverLog has no such precondition). The
  §7.3 suite therefore uses N = 2–16 (plans of 5–75 steps).

The stages, in the order they draw from the case's random generator (which
fixes the text): :func:`_draw_map`, :func:`_draw_objects`,
:func:`_build_plan` (one :class:`_Tour` per truck), then, from the witness's
own generator, :func:`_draw_witness` and :func:`_draw_goals`;
:func:`_problem` writes the text.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from flexrr.generate._base import (
    Case,
    Edge,
    Generated,
    Goal,
    PlanBuilder,
    Step,
    Target,
    adjacency,
    assign,
    connected_graph,
    draw_better_witness,
    edge,
    euclid,
    lengths,
    num,
    numbered,
    problem_document,
    route,
    scatter,
    set_bounds,
    shortest_paths,
    symmetric_init,
    tightness_notes,
    toward_witness,
    typed_objects,
)

DOMAIN = "driverlog"

#: §7.3: 15 sizes × 15 seeds = 225 cases with plans of 5..75 steps.
SCALING_SIZES = tuple(range(2, 17))
SCALING_SEEDS = 15
#: Plans of about 100, 150 and 200 steps.
EXTENDED_SIZES = (24, 34, 44)

Adjacency = list[list[tuple[int, float]]]
Cost = dict[str | None, tuple[float, float]]  # modality -> (time, fuel) of one step


@dataclass(frozen=True, slots=True)
class _Map:
    """The locations, the roads (``link``) and footpaths (``path``) with their times, both ways."""

    locs: tuple[str, ...]
    normal: dict[Edge, int]  # time-to-drive-normal of each road, in edge order
    fast: dict[Edge, int]  # time-to-drive-fast
    walk: dict[Edge, int]  # time-to-walk of each footpath, in edge order
    road: Adjacency  # weighted by the normal drive
    foot: Adjacency  # weighted by the walk


def _draw_map(rng: random.Random, n: int) -> _Map:
    points = scatter(rng, n, 25 * math.sqrt(n) + 20)
    links = connected_graph(rng, points, rng.uniform(0.2, 0.5))
    paths = connected_graph(rng, points, rng.uniform(0.1, 0.3))
    normal = lengths(points, links, per=2, least=2)
    fast = {e: max(1, min(t - 1, round(t * rng.uniform(0.5, 0.75)))) for e, t in normal.items()}
    walk = {
        e: max(2, round(max(1.0, euclid(points[e[0]], points[e[1]]) / 2) * rng.uniform(2, 3)))
        for e in sorted(paths)
    }
    road = adjacency(n, links, {e: float(t) for e, t in normal.items()})
    foot = adjacency(n, paths, {e: float(t) for e, t in walk.items()})
    return _Map(tuple(numbered("s", n)), normal, fast, walk, road, foot)


@dataclass(frozen=True, slots=True)
class _Objects:
    """Packages (origin, destination) and, per truck, where it and its driver start, its capacity and fuel rates."""

    origin: tuple[int, ...]
    dest: tuple[int, ...]
    truck_at: tuple[int, ...]
    driver_at: tuple[int, ...]
    capacity: tuple[int, ...]
    rate_normal: tuple[int, ...]  # fuel-per-minute-normal of the empty truck
    rate_fast: tuple[int, ...]


def _draw_objects(rng: random.Random, n: int) -> _Objects:
    n_packages = max(1, n // 2)
    n_trucks = 1 + n // 12
    origin = tuple(rng.randrange(n) for _ in range(n_packages))
    dest = tuple(rng.choice([j for j in range(n) if j != o]) for o in origin)
    truck_at = tuple(rng.randrange(n) for _ in range(n_trucks))
    driver_at = tuple(rng.randrange(n) for _ in range(n_trucks))
    capacity = tuple(rng.randint(2, 4) for _ in range(n_trucks))
    rate_normal = tuple(rng.randint(1, 3) for _ in range(n_trucks))
    rate_fast = tuple(r + rng.randint(2, 4) for r in rate_normal)
    return _Objects(origin, dest, truck_at, driver_at, capacity, rate_normal, rate_fast)


class _Plan(PlanBuilder[Cost]):
    """The plan being built; for each step, the time and fuel each modality would cost (the domain's model).

    Loading changes the fuel rates by the load, which no modality changes, so
    every step's cost is known once the plan is: any modality assignment's
    time and fuel are sums.
    """

    def values(self, modalities: list[str | None]) -> tuple[float, float]:
        time = sum(c[m][0] for c, m in zip(self.model, modalities, strict=True))
        fuel = sum(c[m][1] for c, m in zip(self.model, modalities, strict=True))
        return time, fuel


class _Tour:
    """One truck's part of the plan while it is built: where the truck is, whether its driver is aboard, its load."""

    def __init__(self, plan: _Plan, roads: _Map, objects: _Objects, k: int, packages: list[int]) -> None:
        self.plan, self.map, self.objects, self.k = plan, roads, objects, k
        self.truck, self.driver = f"t{k + 1}", f"d{k + 1}"
        self.here = objects.driver_at[k]
        self.aboard = False
        self.load = 0
        self.carried: list[int] = []
        self.waiting = sorted(packages)

    @property
    def done(self) -> bool:
        return not self.carried and not self.waiting

    def walk_to_truck(self) -> None:
        """The driver walks to the truck along the quickest footpaths."""
        locs = self.map.locs
        for node in route(self.map.foot, self.here, [self.objects.truck_at[self.k]]):
            t = self.map.walk[edge(self.here, node)]
            self.plan.add(Step(f"(walk {self.driver} {locs[self.here]} {locs[node]})"), {None: (t, 0.0)})
            self.here = node

    def stop(self, rng: random.Random) -> None:
        """Where something is to be unloaded or loaded: get off, unload, load (up to the capacity)."""
        o, here, at = self.objects, self.here, f"{self.truck} {self.map.locs[self.here]}"
        drops = [p for p in self.carried if o.dest[p] == here]
        room = o.capacity[self.k] - (len(self.carried) - len(drops))
        picks = [p for p in self.waiting if o.origin[p] == here][: max(0, room)]
        if not drops and not picks:
            return
        if self.aboard:
            self.plan.add(Step(f"(disembarktruck {self.driver} {at})"), {None: (1, 0.0)})
            self.aboard = False
        for p in drops:
            self.plan.add(Step(f"(unloadtruck o{p + 1} {at})"), {None: (2, 0.0)})
            self.carried.remove(p)
            self.load -= 1
        for p in picks:
            allowed = self.load < o.capacity[self.k] / 2  # loadtruck @normal's precondition
            modality = "normal" if allowed and rng.random() < 0.7 else "safe"
            options = ("safe", "normal") if allowed else ("safe",)
            self.plan.add(
                Step(f"(loadtruck o{p + 1} {at})", modality, options), {"safe": (4, 0.0), "normal": (2, 0.0)}
            )
            self.waiting.remove(p)
            self.carried.append(p)
            self.load += 1

    def drive(self, rng: random.Random) -> None:
        """Board if need be and drive along the quickest roads to the nearest place to deliver or (with room) collect."""
        o, locs, k = self.objects, self.map.locs, self.k
        if not self.aboard:
            self.plan.add(
                Step(f"(boardtruck {self.driver} {self.truck} {locs[self.here]})"), {None: (1, 0.0)}
            )
            self.aboard = True
        stops = {o.dest[p] for p in self.carried}
        if len(self.carried) < o.capacity[k]:
            stops |= {o.origin[p] for p in self.waiting}
        for node in route(self.map.road, self.here, stops):
            e = edge(self.here, node)
            extra = self.load * (self.load + 1) / 2  # what loading has added to both rates
            modality = "normal" if rng.random() < 0.6 else "fast"
            action = f"(drivetruck {self.truck} {locs[self.here]} {locs[node]} {self.driver})"
            normal, fast = self.map.normal[e], self.map.fast[e]
            cost: Cost = {
                "normal": (normal, (o.rate_normal[k] + extra) * normal),
                "fast": (fast, (o.rate_fast[k] + extra) * fast),
            }
            self.plan.add(Step(action, modality, ("normal", "fast")), cost)
            self.here = node


def _build_plan(rng: random.Random, roads: _Map, objects: _Objects) -> _Plan:
    """Each package to the truck nearest by road; then each truck's tour in turn (see :class:`_Tour`)."""
    from_truck = [shortest_paths(roads.road, at)[0] for at in objects.truck_at]
    assigned = assign(
        len(objects.origin), len(objects.truck_at), lambda k, p: from_truck[k][objects.origin[p]]
    )
    plan = _Plan()
    for k, packages in enumerate(assigned):
        if not packages:
            continue
        tour = _Tour(plan, roads, objects, k, packages)
        tour.walk_to_truck()
        tour.stop(rng)
        while not tour.done:
            tour.drive(rng)
            tour.stop(rng)
    return plan


#: Witnesses drawn before the plan stands as its own (a few suffice where a better one exists).
WITNESS_TRIES = 10000


def _draw_witness(rng: random.Random, plan: _Plan) -> list[str | None]:
    """The plan with other modalities, quicker or more frugal than the plan (one changed drive always is)."""
    time, fuel = plan.values([s.modality for s in plan.steps])

    def better(witness: list[str | None]) -> bool:
        w_time, w_fuel = plan.values(witness)
        return w_time < time - 0.05 or w_fuel < fuel - 0.05

    witness = draw_better_witness(rng, plan.steps, better, tries=WITNESS_TRIES)
    # none when no other modality of the plan's drives is quicker or more frugal (e.g. generated driverlog
    # size 3 seed 27): the plan is its own witness (it drew forever before)
    return witness if witness is not None else [s.modality for s in plan.steps]


def _draw_goals(
    rng: random.Random, plan: _Plan, witness: list[str | None], hard: bool, tightness: float | None
) -> list[Goal]:
    """The time and fuel goals, each a tightness of the way from the plan's value to the witness's."""
    (time, fuel), (w_time, w_fuel) = plan.values([s.modality for s in plan.steps]), plan.values(witness)
    targets = [
        Target("time", "(time-spent)", time, w_time, upper=True),
        Target("fuel", "(fuel-used)", fuel, w_fuel, upper=True),
    ]
    return set_bounds(targets, toward_witness(rng, tightness, hard))


def _init(roads: _Map, objects: _Objects) -> list[str]:
    locs = roads.locs
    init = [
        f"(pos t{k + 1} {locs[truck]}) (empty t{k + 1}) (pos d{k + 1} {locs[driver]})"
        for k, (truck, driver) in enumerate(zip(objects.truck_at, objects.driver_at, strict=True))
    ]
    init += [f"(pos o{p + 1} {locs[at]})" for p, at in enumerate(objects.origin)]
    drives = [("time-to-drive-normal", roads.normal), ("time-to-drive-fast", roads.fast)]
    init += symmetric_init(locs, roads.normal, "link", drives)
    init += symmetric_init(locs, roads.walk, "path", [("time-to-walk", roads.walk)])
    for k, (normal, fast, capacity) in enumerate(
        zip(objects.rate_normal, objects.rate_fast, objects.capacity, strict=True)
    ):
        tk = f"t{k + 1}"
        init.append(
            f"(= (fuel-per-minute-normal {tk}) {normal}) (= (fuel-per-minute-fast {tk}) {fast})"
            f" (= (load {tk}) 0) (= (capacity {tk}) {capacity})"
        )
    return [*init, "(= (fuel-used) 0)", "(= (time-spent) 0)"]


def _problem(case: Case, roads: _Map, objects: _Objects, goals: list[Goal]) -> str:
    locs, n_packages, n_trucks = roads.locs, len(objects.origin), len(objects.truck_at)
    time, fuel = goals
    comments = (
        case.generated_by(f"{len(locs)} locations, {n_packages} package(s), {n_trucks} truck(s)"),
        f"; The plan predicts time-spent {num(round(time.target.value, 4))}, fuel-used"
        f" {num(round(fuel.target.value, 4))}; the witness {num(round(time.target.reference, 4))},"
        f" {num(round(fuel.target.reference, 4))}.\n",
        f"; Tightness (of the way to the witness): {tightness_notes(goals)}.\n",
    )
    objects_text = typed_objects(
        [
            (locs, "location"),
            (numbered("d", n_trucks), "driver"),
            (numbered("t", n_trucks), "truck"),
            (numbered("o", n_packages), "obj"),
        ]
    )
    packages = [f"(pos o{p + 1} {locs[d]})" for p, d in enumerate(objects.dest)]
    text_goals = packages + [g.text for g in goals]
    return problem_document(comments, case.name, "driverlog", objects_text, _init(roads, objects), text_goals)


def generate(size: int, seed: int, *, hard: bool = False, tightness: float | None = None) -> Generated:
    """A DriverLog problem with ``size`` locations and its plan (see the module's docstring)."""
    case = Case.checked(DOMAIN, size, seed, hard, least=2, counted="locations")
    rng = case.rng()
    roads = _draw_map(rng, size)
    objects = _draw_objects(rng, size)
    plan = _build_plan(rng, roads, objects)
    wrng = case.rng("witness")
    witness = _draw_witness(wrng, plan)
    goals = _draw_goals(wrng, plan, witness, hard, tightness)
    kept = witness if all(g.reference_meets for g in goals) else None
    return case.result(_problem(case, roads, objects, goals), plan.steps, witness=kept)
