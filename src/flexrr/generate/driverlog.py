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
"""

from __future__ import annotations

import math

from flexrr.generate._base import (
    Generated,
    Step,
    adjacency,
    bound,
    case_name,
    connected_graph,
    draw_toward,
    draw_witness,
    euclid,
    nearest,
    num,
    path_to,
    plan_text,
    problem_document,
    rng_for,
    scatter,
    shortest_paths,
)

DOMAIN = "driverlog"

#: §7.3: 15 sizes × 15 seeds = 225 cases with plans of 5..75 steps.
SCALING_SIZES = tuple(range(2, 17))
SCALING_SEEDS = 15
#: Plans of about 100, 150 and 200 steps.
EXTENDED_SIZES = (24, 34, 44)


class _Plan:
    """The plan being built; for each step, the time and fuel each modality would cost (the domain's model).

    Loading changes the fuel rates by the load, which no modality changes, so
    every step's cost is known once the plan is: any modality assignment's
    time and fuel are sums.
    """

    def __init__(self) -> None:
        self.steps: list[Step] = []
        self.cost: list[dict[str | None, tuple[float, float]]] = []

    def add(self, step: Step, cost: dict[str | None, tuple[float, float]]) -> None:
        self.steps.append(step)
        self.cost.append(cost)

    def values(self, modalities: list[str | None]) -> tuple[float, float]:
        time = sum(c[m][0] for c, m in zip(self.cost, modalities, strict=True))
        fuel = sum(c[m][1] for c, m in zip(self.cost, modalities, strict=True))
        return time, fuel


def generate(size: int, seed: int, *, hard: bool = False, tightness: float | None = None) -> Generated:
    """A DriverLog problem with ``size`` locations and its plan (see the module's docstring)."""
    if size < 2:
        raise ValueError("driverlog: size (number of locations) must be at least 2")
    rng = rng_for(DOMAIN, size, seed)
    n = size
    locs = [f"s{i + 1}" for i in range(n)]
    points = scatter(rng, n, 25 * math.sqrt(n) + 20)
    links = connected_graph(rng, points, rng.uniform(0.2, 0.5))
    paths = connected_graph(rng, points, rng.uniform(0.1, 0.3))
    normal = {e: max(2, round(euclid(points[e[0]], points[e[1]]) / 2)) for e in sorted(links)}
    fast = {e: max(1, min(t - 1, round(t * rng.uniform(0.5, 0.75)))) for e, t in normal.items()}
    walk = {
        e: max(2, round(max(1.0, euclid(points[e[0]], points[e[1]]) / 2) * rng.uniform(2, 3)))
        for e in sorted(paths)
    }
    road = adjacency(n, links, {e: float(t) for e, t in normal.items()})
    foot = adjacency(n, paths, {e: float(t) for e, t in walk.items()})

    n_packages = max(1, n // 2)
    n_trucks = 1 + n // 12
    origin = [rng.randrange(n) for _ in range(n_packages)]
    dest = [rng.choice([j for j in range(n) if j != o]) for o in origin]
    truck_at = [rng.randrange(n) for _ in range(n_trucks)]
    driver_at = [rng.randrange(n) for _ in range(n_trucks)]
    capacity = [rng.randint(2, 4) for _ in range(n_trucks)]
    rate_normal = [rng.randint(1, 3) for _ in range(n_trucks)]
    rate_fast = [r + rng.randint(2, 4) for r in rate_normal]

    from_truck = [shortest_paths(road, truck_at[k])[0] for k in range(n_trucks)]
    assigned: list[list[int]] = [[] for _ in range(n_trucks)]
    for p in range(n_packages):
        k = min(range(n_trucks), key=lambda k: (from_truck[k][origin[p]], len(assigned[k]), k))
        assigned[k].append(p)

    plan = _Plan()
    for k in range(n_trucks):
        if not assigned[k]:
            continue
        truck, driver = f"t{k + 1}", f"d{k + 1}"
        here = driver_at[k]
        _, prev = shortest_paths(foot, here)
        for node in path_to(prev, here, truck_at[k]):
            t = walk[(min(here, node), max(here, node))]
            plan.add(Step(f"(walk {driver} {locs[here]} {locs[node]})"), {None: (t, 0.0)})
            here = node
        aboard = False
        load = 0
        carried: list[int] = []
        waiting = sorted(assigned[k])
        while True:
            drops = [p for p in carried if dest[p] == here]
            room = capacity[k] - (len(carried) - len(drops))
            picks = [p for p in waiting if origin[p] == here][: max(0, room)]
            if drops or picks:
                if aboard:
                    plan.add(Step(f"(disembarktruck {driver} {truck} {locs[here]})"), {None: (1, 0.0)})
                    aboard = False
                for p in drops:
                    plan.add(Step(f"(unloadtruck o{p + 1} {truck} {locs[here]})"), {None: (2, 0.0)})
                    carried.remove(p)
                    load -= 1
                for p in picks:
                    allowed = load < capacity[k] / 2  # loadtruck @normal's precondition
                    modality = "normal" if allowed and rng.random() < 0.7 else "safe"
                    options = ("safe", "normal") if allowed else ("safe",)
                    step = Step(f"(loadtruck o{p + 1} {truck} {locs[here]})", modality, options)
                    plan.add(step, {"safe": (4, 0.0), "normal": (2, 0.0)})
                    waiting.remove(p)
                    carried.append(p)
                    load += 1
            if not carried and not waiting:
                break
            if not aboard:
                plan.add(Step(f"(boardtruck {driver} {truck} {locs[here]})"), {None: (1, 0.0)})
                aboard = True
            dist, prev = shortest_paths(road, here)
            stops = {dest[p] for p in carried}
            if len(carried) < capacity[k]:
                stops |= {origin[p] for p in waiting}
            for node in path_to(prev, here, nearest(dist, stops)):
                e = (min(here, node), max(here, node))
                extra = load * (load + 1) / 2  # what loading has added to both rates
                modality = "normal" if rng.random() < 0.6 else "fast"
                step = Step(
                    f"(drivetruck {truck} {locs[here]} {locs[node]} {driver})", modality, ("normal", "fast")
                )
                plan.add(
                    step,
                    {
                        "normal": (normal[e], (rate_normal[k] + extra) * normal[e]),
                        "fast": (fast[e], (rate_fast[k] + extra) * fast[e]),
                    },
                )
                here = node

    own = [s.modality for s in plan.steps]
    time, fuel = plan.values(own)
    wrng = rng_for(DOMAIN, size, seed, "witness")
    rate = wrng.uniform(0.15, 0.5)
    while True:  # a witness better than the plan on time or fuel (one changed drive always is)
        witness = draw_witness(wrng, plan.steps, rate)
        w_time, w_fuel = plan.values(witness)
        if w_time < time - 0.05 or w_fuel < fuel - 0.05:
            break
    beyond = 0.35 if hard else 0.1
    u_time = draw_toward(wrng, tightness, beyond)
    u_fuel = draw_toward(wrng, tightness, beyond)
    time_bound = bound(time, w_time, u_time, upper=True)
    fuel_bound = bound(fuel, w_fuel, u_fuel, upper=True)
    witness_ok = time_bound > w_time + 1e-6 and fuel_bound > w_fuel + 1e-6

    name = case_name(DOMAIN, size, seed, hard)
    init: list[str] = []
    for k in range(n_trucks):
        init.append(
            f"(pos t{k + 1} {locs[truck_at[k]]}) (empty t{k + 1}) (pos d{k + 1} {locs[driver_at[k]]})"
        )
    for p in range(n_packages):
        init.append(f"(pos o{p + 1} {locs[origin[p]]})")
    for i, j in sorted(links):
        a, b = locs[i], locs[j]
        init.append(f"(link {a} {b}) (link {b} {a})")
        init.append(
            f"(= (time-to-drive-normal {a} {b}) {normal[(i, j)]}) (= (time-to-drive-normal {b} {a}) {normal[(i, j)]})"
        )
        init.append(
            f"(= (time-to-drive-fast {a} {b}) {fast[(i, j)]}) (= (time-to-drive-fast {b} {a}) {fast[(i, j)]})"
        )
    for i, j in sorted(paths):
        a, b = locs[i], locs[j]
        init.append(f"(path {a} {b}) (path {b} {a})")
        init.append(f"(= (time-to-walk {a} {b}) {walk[(i, j)]}) (= (time-to-walk {b} {a}) {walk[(i, j)]})")
    for k in range(n_trucks):
        tk = f"t{k + 1}"
        init.append(
            f"(= (fuel-per-minute-normal {tk}) {rate_normal[k]}) (= (fuel-per-minute-fast {tk}) {rate_fast[k]})"
            f" (= (load {tk}) 0) (= (capacity {tk}) {capacity[k]})"
        )
    init += ["(= (fuel-used) 0)", "(= (time-spent) 0)"]
    goals = [f"(pos o{p + 1} {locs[dest[p]]})" for p in range(n_packages)]
    goals += [f"(< (time-spent) {num(time_bound)})", f"(< (fuel-used) {num(fuel_bound)})"]
    objects = (
        f"{' '.join(locs)} - location\n"
        f"            {' '.join(f'd{k + 1}' for k in range(n_trucks))} - driver\n"
        f"            {' '.join(f't{k + 1}' for k in range(n_trucks))} - truck\n"
        f"            {' '.join(f'o{p + 1}' for p in range(n_packages))} - obj"
    )
    comments = (
        f"; Generated by flexrr.generate.driverlog: {n} locations, {n_packages} package(s),"
        f" {n_trucks} truck(s), seed {seed}{', hard' if hard else ''}.\n",
        f"; The plan predicts time-spent {num(round(time, 4))}, fuel-used {num(round(fuel, 4))};"
        f" the witness {num(round(w_time, 4))}, {num(round(w_fuel, 4))}.\n",
        f"; Tightness (of the way to the witness): time {u_time:.3f}, fuel {u_fuel:.3f}.\n",
    )
    problem = problem_document(comments, name, "driverlog", objects, init, goals)
    header = f"{name}: {len(plan.steps)} step(s)"
    return Generated(
        name,
        DOMAIN,
        problem,
        plan_text(header, plan.steps),
        size,
        seed,
        hard,
        plan_text(f"{header}, witness", plan.steps, witness) if witness_ok else None,
    )
