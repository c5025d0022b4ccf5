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
"""

from __future__ import annotations

import math

from flexrr.generate._base import (
    Generated,
    adjacency,
    bound,
    case_name,
    connected_graph,
    draw_tightness,
    euclid,
    nearest,
    num,
    path_to,
    problem_document,
    rng_for,
    scatter,
    shortest_paths,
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


class _Plan:
    """The plan being built, with the values its own modalities give (the domain's model)."""

    def __init__(self, memory: int, stored: int) -> None:
        self.lines: list[str] = []
        self.memory = memory - stored
        self.stored = stored
        self.time = 0.0
        self.power = 0.0
        self.comm_cost = 0
        self.infoloss = 0
        self.pictures: list[str] = []

    def drive(self, a: str, b: str, distance: int, modality: str) -> None:
        speed, cons = DRIVE[modality]
        self.lines.append(f"(drive r1 {a} {b}) @{modality}")
        self.time += distance / speed
        self.power += cons * (distance / speed)

    def picture(self, site: str, modality: str) -> None:
        used, loss = PICTURE[modality]
        self.lines.append(f"(tp r1 {site}) @{modality}")
        self.memory -= used
        self.stored += used
        self.infoloss += loss
        self.time += 1
        self.pictures.append(modality)

    def comm(self, site: str) -> tuple[float, float]:
        """A ``ch1`` transmission of everything stored; returns its (time, energy)."""
        bandwidth, cons, cost = CHANNEL["ch1"]
        self.lines.append(f"(comm r1 {site}) @ch1")
        duration = self.stored / bandwidth
        self.time += duration
        self.power += cons * duration
        self.comm_cost += cost
        self.memory += self.stored
        self.stored = 0
        return duration, cons * duration


def generate(size: int, seed: int, *, hard: bool = False, tightness: float | None = None) -> Generated:
    """A rover problem with ``size`` sites and its plan (see the module's docstring)."""
    if size < 1:
        raise ValueError("rover: size (number of sites) must be at least 1")
    rng = rng_for(DOMAIN, size, seed)
    n = size
    sites = [f"s{i + 1}" for i in range(n)]
    points = scatter(rng, n, 15 * math.sqrt(n) + 20)
    edges = connected_graph(rng, points, rng.uniform(0.6, 0.95), NEIGHBOURS)
    dist = {e: max(1, round(euclid(points[e[0]], points[e[1]]))) for e in edges}
    adj = adjacency(n, edges, {e: float(d) for e, d in dist.items()})
    start = rng.randrange(n)
    targets = sorted(rng.sample(range(n), n // 2))
    memory = 2 * rng.randint(4, 9)
    stored = 2 if not targets else 0

    plan = _Plan(memory, stored)
    here = start
    todo = set(targets)
    while todo:
        d, prev = shortest_paths(adj, here)
        goal = nearest(d, todo)
        for node in path_to(prev, here, goal):
            edge = (min(here, node), max(here, node))
            modality = rng.choices(("cruise", "safe", "agile"), (0.6, 0.2, 0.2))[0]
            plan.drive(sites[here], sites[node], dist[edge], modality)
            here = node
        todo.discard(goal)
        picture = "hr" if rng.random() < 0.75 else "lr"
        if plan.memory < PICTURE[picture][0]:
            plan.comm(sites[here])
        plan.picture(sites[here], picture)
    relaxed_time, relaxed_power = plan.time, plan.power
    plan.comm(sites[here])

    power0 = 10 * math.ceil(plan.power * rng.uniform(1.3, 2.0) / 10) + 50
    u_time = draw_tightness(rng, tightness, -0.1, 0.95)
    u_power = draw_tightness(rng, tightness, -0.1, 0.95)
    time_bound = bound(plan.time, relaxed_time, u_time, upper=True)
    power_bound = bound(power0 - plan.power, power0 - relaxed_power, u_power, upper=False)
    goals = [f"(info r1 {sites[t]})" for t in targets]
    goals += [
        f"(> (power r1) {num(power_bound)})",
        f"(< (time) {num(time_bound)})",
        f"(= (memory r1) {memory})",
    ]
    hard_note = ""
    if hard:
        hrng = rng_for(DOMAIN, size, seed, "hard")
        switches = hrng.randint(0, 1)
        degrade = hrng.randint(0, math.ceil(len(plan.pictures) / 4))
        goals += [
            f"(<= (comm_cost) {plan.comm_cost + 2 * switches})",
            f"(<= (infoloss) {plan.infoloss + 2 * degrade})",
        ]
        hard_note = f"; hard: at most {switches} ch1->ch2 switch(es), {degrade} hr->lr picture(s)\n"

    name = case_name(DOMAIN, size, seed, hard)
    init = [f"(in r1 {sites[start]})"]
    for (i, j), d_ij in sorted(dist.items()):
        init.append(f"(road {sites[i]} {sites[j]}) (road {sites[j]} {sites[i]})")
        init.append(
            f"(= (distance {sites[i]} {sites[j]}) {d_ij}) (= (distance {sites[j]} {sites[i]}) {d_ij})"
        )
    init += [
        f"(= (power r1) {power0})",
        f"(= (memory r1) {memory - stored})",
        f"(= (memoryc r1) {stored})",
        "(= (powerc r1) 0)",
        "(= (time) 0)",
        "(= (infoloss) 0)",
        "(= (comm_cost) 0)",
    ]
    for modality, (speed, cons) in DRIVE.items():
        init.append(f"(= ({modality}_speed r1) {num(speed)}) (= ({modality}_cons r1) {num(cons)})")
    for channel, (bandwidth, cons, _cost) in CHANNEL.items():
        init.append(f"(= (bandwidth-{channel} r1) {num(bandwidth)}) (= ({channel}-cons r1) {num(cons)})")
    comments = (
        f"; Generated by flexrr.generate.rover: {n} site(s), {len(targets)} target(s), seed {seed}"
        f"{', hard' if hard else ''}.\n",
        f"; The plan predicts time {num(round(plan.time, 4))}, power used {num(round(plan.power, 4))};"
        f" without its final comm {num(round(relaxed_time, 4))}, {num(round(relaxed_power, 4))}.\n",
        f"; Tightness: time {u_time:.3f}, power {u_power:.3f} (of the final comm's time and energy).\n",
        hard_note,
    )
    objects = f"r1 - robot {' '.join(sites)} - site"
    problem = problem_document(comments, name, "planetary-rover", objects, init, goals)
    plan_text = (
        f"; {name}: {len(plan.lines)} step(s), visiting the targets in nearest-neighbour order\n"
        + "".join(line + "\n" for line in plan.lines)
    )
    return Generated(name, DOMAIN, problem, plan_text, size, seed, hard)
