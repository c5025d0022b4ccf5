"""Planetary Rover problems and plans (thesis App. B.1, §7.2, §7.3) on the shipped ``rover`` domain.

What is generated, for ``size`` = N sites and a seed:

* **Map.** N sites ``s1..sN`` scattered in a square whose side grows with
  √N (so that neighbouring sites stay 10–40 units apart at every size);
  roads both ways along a random tree (each site joined to the nearest site
  already joined) plus every other pair with a probability drawn in
  [0.6, 0.95] (above 45 sites, only pairs among a site's 44 nearest);
  ``distance`` is the rounded Euclidean distance (at least 1).
* **Mission.** One rover ``r1`` on a random site. ⌊N/2⌋ random sites are
  targets (the start may be one); the goal has ``(info r1 s)`` for each. The
  rover is the one of ``fig6-2.pddl`` (speeds, consumptions, bandwidths); its
  memory holds M = 2·k units, k drawn in 4..9 (k high-resolution pictures).
  With N = 1 there is no target: the rover starts with 2 units of data
  taken before the mission, and the plan is the one ``comm`` that sends it
  (the 1-action plans of §7.3).
* **Plan** (built, no planner): from the start, the nearest target not yet
  visited (shortest road distance), reached by ``drive`` steps along the
  shortest path; a ``tp`` there; whenever the next picture would not fit in
  memory, a ``comm`` at the current site first; a final ``comm`` at the end
  (App. B.1: the final communication is mandatory, ``(= (memory r1) M)``).
  Modalities are those a planner unaware of the final ``comm`` could pick:
  each drive ``cruise`` (60 %), ``safe`` or ``agile`` (20 % each), each
  picture ``hr`` (75 %) or ``lr``, every ``comm`` ``ch1`` (the cheap channel).
  Plans have about N steps (1 at N = 1, 2–4 at N = 2–4, ~50 at N = 45).
* **Numeric goals** (§7.2 *medium*): ``(< (time) Bt)`` and
  ``(> (power r1) Bp)``. They are set as App. B.1 describes: the plan
  *without* its final ``comm`` — the plan the relaxed problem would have
  given — is predicted (time ``t0``, power used ``p0``), the final comm adds
  ``Δt`` time and ``Δp`` energy, and the bounds are placed a fraction
  ``u`` of that addition short of the full plan: ``Bt = t0 + (1 - u)·Δt``,
  ``Bp = P - p0 - (1 - u)·Δp`` (P the initial power, drawn 1.3–2 × the
  plan's need). With ``u`` in (0, 1) the relaxed plan meets the bounds and
  the plan with its inserted comm does not: it is **partially valid at step
  0** and ReCon must find modalities (ch2, low-resolution pictures, faster
  or more frugal drives) that absorb the communication. ``u`` is drawn per
  resource in [-0.1, 0.95] (a resource with ``u <= 0`` is left slack), or
  is the ``tightness`` given.
* **Hard** (§7.2): the same map, mission and plan, plus
  ``(<= (comm_cost) Bc)`` allowing at most one ``ch1 → ch2`` switch (or none:
  Bc is the plan's comm cost plus 0 or 2) and ``(<= (infoloss) Bi)`` allowing
  a few ``hr → lr`` switches (the plan's loss plus 2·j, j in 0..⌈pictures/4⌉):
  the cheap repairs are rationed, so more cases need drive changes or have
  no reconfiguration at all.

The stages, in the order they draw from the case's random generator (which
fixes the text): :func:`_draw_world` (map, mission), :func:`_build_plan`,
:func:`_draw_bounds` (initial power, tightness, hard goals from a generator
of their own), :func:`_problem` (the text).
"""

from __future__ import annotations

import functools
import math
import random
from dataclasses import dataclass

from flexrr.generate._base import (
    Case,
    Edge,
    Generated,
    Goal,
    Step,
    Target,
    adjacency,
    connected_graph,
    draw_tightness,
    edge,
    lengths,
    num,
    numbered,
    problem_document,
    route,
    scatter,
    set_bounds,
    symmetric_init,
    tightness_notes,
    typed_objects,
)

DOMAIN = "rover"

# The rover of fig6-2.pddl (src/flexrr/domains/README.md).
DRIVE = {"safe": (1.0, 10.0), "cruise": (1.25, 16.0), "agile": (2.0, 30.0)}  # speed, power per time unit
PICTURE = {"lr": (1, 3), "hr": (2, 1)}  # memory used, information lost
CHANNEL = {"ch1": (1.0, 6.5, 1), "ch2": (2.0, 7.0, 3)}  # bandwidth, power per time unit, comm cost

#: §7.3: 45 sizes × 9 seeds = 405 cases with plans of 1..~50 steps.
SCALING_SIZES = tuple(range(1, 46))
SCALING_SEEDS = 9
#: Extra roads join only a site's 44 nearest sites (all of them up to 45 sites).
NEIGHBOURS = 44
#: Plans of about 100, 150 and 200 steps.
EXTENDED_SIZES = (88, 132, 172)


@dataclass(frozen=True, slots=True)
class _World:
    """What is drawn before the plan: the map and the mission."""

    sites: tuple[str, ...]
    distance: dict[Edge, int]  # the road's length, both ways
    roads: list[list[tuple[int, float]]]  # adjacency, weighted by distance
    start: int
    targets: tuple[int, ...]
    memory: int  # M, the memory when empty
    stored: int  # data aboard at the start (2 units when there is no target)


def _draw_world(rng: random.Random, n: int) -> _World:
    """The map (sites, roads, distances) and the mission (start, targets, memory)."""
    points = scatter(rng, n, 15 * math.sqrt(n) + 20)
    edges = connected_graph(rng, points, rng.uniform(0.6, 0.95), NEIGHBOURS)
    distance = lengths(points, edges)
    roads = adjacency(n, edges, {e: float(d) for e, d in distance.items()})
    start = rng.randrange(n)
    targets = tuple(sorted(rng.sample(range(n), n // 2)))
    memory = 2 * rng.randint(4, 9)
    return _World(tuple(numbered("s", n)), distance, roads, start, targets, memory, 0 if targets else 2)


class _Plan:
    """The plan being built, with the values its own modalities give (the domain's model)."""

    def __init__(self, memory: int, stored: int) -> None:
        self.steps: list[Step] = []
        self.memory = memory - stored
        self.stored = stored
        self.time = 0.0
        self.power = 0.0
        self.comm_cost = 0
        self.infoloss = 0
        self.pictures: list[str] = []
        self.relaxed_time = 0.0  # time and power used before the final comm
        self.relaxed_power = 0.0

    def drive(self, a: str, b: str, distance: int, modality: str) -> None:
        speed, cons = DRIVE[modality]
        self.steps.append(Step(f"(drive r1 {a} {b})", modality))
        self.time += distance / speed
        self.power += cons * (distance / speed)

    def picture(self, site: str, modality: str) -> None:
        used, loss = PICTURE[modality]
        self.steps.append(Step(f"(tp r1 {site})", modality))
        self.memory -= used
        self.stored += used
        self.infoloss += loss
        self.time += 1
        self.pictures.append(modality)

    def comm(self, site: str) -> None:
        """A ``ch1`` transmission of everything stored."""
        bandwidth, cons, cost = CHANNEL["ch1"]
        self.steps.append(Step(f"(comm r1 {site})", "ch1"))
        duration = self.stored / bandwidth
        self.time += duration
        self.power += cons * duration
        self.comm_cost += cost
        self.memory += self.stored
        self.stored = 0

    def final_comm(self, site: str) -> None:
        """The mandatory last transmission; what the plan used before it is the relaxed plan's."""
        self.relaxed_time, self.relaxed_power = self.time, self.power
        self.comm(site)


def _build_plan(rng: random.Random, world: _World) -> _Plan:
    """Nearest target first along shortest roads, a picture there (a comm first when memory is short), a final comm."""
    plan = _Plan(world.memory, world.stored)
    sites = world.sites
    here = world.start
    todo = set(world.targets)
    while todo:
        for node in route(world.roads, here, todo):
            modality = rng.choices(("cruise", "safe", "agile"), (0.6, 0.2, 0.2))[0]
            plan.drive(sites[here], sites[node], world.distance[edge(here, node)], modality)
            here = node
        todo.discard(here)
        picture = "hr" if rng.random() < 0.75 else "lr"
        if plan.memory < PICTURE[picture][0]:
            plan.comm(sites[here])
        plan.picture(sites[here], picture)
    plan.final_comm(sites[here])
    return plan


@dataclass(frozen=True, slots=True)
class _Bounds:
    """The initial power and the numeric goals: time and power (§7.2 medium), and the hard ones."""

    power0: int
    goals: list[Goal]  # time, power
    hard_goals: list[str]
    hard_note: str  # a comment line, or ""


def _draw_bounds(case: Case, rng: random.Random, plan: _Plan, tightness: float | None) -> _Bounds:
    """Power 1.3–2 × the plan's need; time and power bounds short of the final comm; hard: rationed repairs."""
    power0 = 10 * math.ceil(plan.power * rng.uniform(1.3, 2.0) / 10) + 50
    targets = [
        Target("time", "(time)", plan.time, plan.relaxed_time, upper=True),
        Target("power", "(power r1)", power0 - plan.power, power0 - plan.relaxed_power, upper=False),
    ]
    goals = set_bounds(targets, functools.partial(draw_tightness, rng, tightness, -0.1, 0.95))
    if not case.hard:
        return _Bounds(power0, goals, [], "")
    hrng = case.rng("hard")
    switches = hrng.randint(0, 1)
    degrade = hrng.randint(0, math.ceil(len(plan.pictures) / 4))
    hard_goals = [
        f"(<= (comm_cost) {plan.comm_cost + 2 * switches})",
        f"(<= (infoloss) {plan.infoloss + 2 * degrade})",
    ]
    note = f"; hard: at most {switches} ch1->ch2 switch(es), {degrade} hr->lr picture(s)\n"
    return _Bounds(power0, goals, hard_goals, note)


def _init(world: _World, power0: int) -> list[str]:
    sites = world.sites
    init = [f"(in r1 {sites[world.start]})"]
    init += symmetric_init(sites, world.distance, "road", [("distance", world.distance)])
    init += [
        f"(= (power r1) {power0})",
        f"(= (memory r1) {world.memory - world.stored})",
        f"(= (memoryc r1) {world.stored})",
        "(= (powerc r1) 0)",
        "(= (time) 0)",
        "(= (infoloss) 0)",
        "(= (comm_cost) 0)",
    ]
    for modality, (speed, cons) in DRIVE.items():
        init.append(f"(= ({modality}_speed r1) {num(speed)}) (= ({modality}_cons r1) {num(cons)})")
    for channel, (bandwidth, cons, _cost) in CHANNEL.items():
        init.append(f"(= (bandwidth-{channel} r1) {num(bandwidth)}) (= ({channel}-cons r1) {num(cons)})")
    return init


def _problem(case: Case, world: _World, plan: _Plan, bounds: _Bounds) -> str:
    time_goal, power_goal = bounds.goals
    goals = [f"(info r1 {world.sites[t]})" for t in world.targets]
    goals += [power_goal.text, time_goal.text, f"(= (memory r1) {world.memory})", *bounds.hard_goals]
    comments = (
        case.generated_by(f"{len(world.sites)} site(s), {len(world.targets)} target(s)"),
        f"; The plan predicts time {num(round(plan.time, 4))}, power used {num(round(plan.power, 4))};"
        f" without its final comm {num(round(plan.relaxed_time, 4))}, {num(round(plan.relaxed_power, 4))}.\n",
        f"; Tightness: {tightness_notes(bounds.goals)} (of the final comm's time and energy).\n",
        bounds.hard_note,
    )
    objects = typed_objects([(["r1"], "robot"), (world.sites, "site")], " ")
    init = _init(world, bounds.power0)
    return problem_document(comments, case.name, "planetary-rover", objects, init, goals)


def generate(size: int, seed: int, *, hard: bool = False, tightness: float | None = None) -> Generated:
    """A rover problem with ``size`` sites and its plan (see the module's docstring)."""
    case = Case.checked(DOMAIN, size, seed, hard, least=1, counted="sites")
    rng = case.rng()
    world = _draw_world(rng, size)
    plan = _build_plan(rng, world)
    bounds = _draw_bounds(case, rng, plan, tightness)
    return case.result(
        _problem(case, world, plan, bounds), plan.steps, ", visiting the targets in nearest-neighbour order"
    )
