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
"""

from __future__ import annotations

import math

from flexrr.generate._base import (
    Generated,
    Step,
    bound,
    case_name,
    draw_toward,
    draw_witness,
    euclid,
    num,
    plan_text,
    problem_document,
    rng_for,
    scatter,
)

DOMAIN = "zenotravel"

#: §7.2: 9 sizes (passengers) × 9 seeds = 81 cases.
COMPETENCE_SIZES = tuple(range(4, 13))
#: Plans of about 100, 150 and 200 steps.
EXTENDED_SIZES = (34, 52, 70)

BOARD = {"normal": (240, 1), "express": (120, 4)}  # time, cost


def _aircraft_count(passengers: int) -> int:
    return 1 + (passengers >= 7) + (passengers >= 20) + (passengers >= 40)


def generate(size: int, seed: int, *, hard: bool = False, tightness: float | None = None) -> Generated:
    """A ZenoTravel problem with ``size`` passengers and its plan (see the module's docstring)."""
    if size < 1:
        raise ValueError("zenotravel: size (number of passengers) must be at least 1")
    rng = rng_for(DOMAIN, size, seed)
    n_persons = size
    n_cities = rng.randint(4, max(10, n_persons // 2))
    n_planes = _aircraft_count(n_persons)
    cities = [f"c{i + 1}" for i in range(n_cities)]
    points = scatter(rng, n_cities, 1500)
    dist = [[max(100, round(euclid(a, b))) for b in points] for a in points]
    longest = max(dist[i][j] for i in range(n_cities) for j in range(n_cities) if i != j)

    cruise_burn = [rng.randint(3, 5) for _ in range(n_planes)]
    zoom_burn = [b + rng.randint(2, 4) for b in cruise_burn]
    inv_cruise = [rng.randint(10, 14) for _ in range(n_planes)]
    inv_zoom = [s - rng.randint(3, 5) for s in inv_cruise]
    capacity = [
        100 * math.ceil(zoom_burn[a] * longest * rng.uniform(1.1, 2.2) / 100) for a in range(n_planes)
    ]
    fuel0 = [100 * round(capacity[a] * rng.uniform(0.4, 1.0) / 100) for a in range(n_planes)]
    plane_at = [rng.randrange(n_cities) for _ in range(n_planes)]
    origin = [rng.randrange(n_cities) for _ in range(n_persons)]
    dest = [rng.choice([c for c in range(n_cities) if c != o]) for o in origin]

    assigned: list[list[int]] = [[] for _ in range(n_planes)]
    for p in range(n_persons):
        a = min(
            range(n_planes),
            key=lambda a: (
                dist[plane_at[a]][origin[p]] if plane_at[a] != origin[p] else 0,
                len(assigned[a]),
                a,
            ),
        )
        assigned[a].append(p)

    steps: list[Step] = []
    # what each step is, for the model: ("board", None) / ("fly", (aircraft, distance)) / ("refuel", aircraft)
    kinds: list[tuple[str, tuple[int, int] | int | None]] = []
    for a in range(n_planes):
        if not assigned[a]:
            continue
        plane = f"f{a + 1}"
        here = plane_at[a]
        fuel = float(fuel0[a])
        aboard: list[int] = []
        waiting = sorted(assigned[a])
        while True:
            for p in [p for p in aboard if dest[p] == here]:
                modality = "normal" if rng.random() < 0.8 else "express"
                steps.append(
                    Step(f"(debark p{p + 1} {plane} {cities[here]})", modality, ("normal", "express"))
                )
                kinds.append(("board", None))
                aboard.remove(p)
            for p in [p for p in waiting if origin[p] == here]:
                modality = "normal" if rng.random() < 0.8 else "express"
                steps.append(
                    Step(f"(board p{p + 1} {plane} {cities[here]})", modality, ("normal", "express"))
                )
                kinds.append(("board", None))
                waiting.remove(p)
                aboard.append(p)
            if not aboard and not waiting:
                break
            stops = {dest[p] for p in aboard} | {origin[p] for p in waiting}
            to = min(stops, key=lambda c: (dist[here][c], c))
            d = dist[here][to]
            modality = "cruise" if rng.random() < 0.6 else "zoom"
            burn = d * (cruise_burn[a] if modality == "cruise" else zoom_burn[a])
            if fuel < burn:
                steps.append(Step(f"(refuel {plane} {cities[here]})"))
                kinds.append(("refuel", a))
                fuel = float(capacity[a])
            steps.append(Step(f"(fly {plane} {cities[here]} {cities[to]})", modality, ("cruise", "zoom")))
            kinds.append(("fly", (a, d)))
            fuel -= burn
            here = to

    def values(modalities: list[str | None]) -> tuple[float, float, dict[int, float], int, bool]:
        """time-spent, total-fuel-used, fuel left per aircraft that flies, cost, and whether every flight had the fuel."""
        time, used, cost, ok = 0.0, 0.0, 0, True
        fuel = {a: float(fuel0[a]) for a in range(n_planes)}
        flown: set[int] = set()
        for (kind, arg), m in zip(kinds, modalities, strict=True):
            if kind == "board":
                assert m is not None
                time += BOARD[m][0]
                cost += BOARD[m][1]
            elif kind == "refuel":
                assert isinstance(arg, int)
                ok = ok and fuel[arg] < capacity[arg]
                fuel[arg] = float(capacity[arg])
                time += 900
            else:
                assert isinstance(arg, tuple)
                a, d = arg
                burn = d * (cruise_burn[a] if m == "cruise" else zoom_burn[a])
                ok = ok and fuel[a] >= burn
                fuel[a] -= burn
                used += burn
                time += d * (inv_cruise[a] if m == "cruise" else inv_zoom[a])
                flown.add(a)
        return time, used, {a: fuel[a] for a in sorted(flown)}, cost, ok

    own = [st.modality for st in steps]
    time, used, left, cost, ok = values(own)
    assert ok
    wrng = rng_for(DOMAIN, size, seed, "witness")
    rate = wrng.uniform(0.15, 0.5)
    for _ in range(1000):  # a witness with the fuel for its flights, better than the plan somewhere
        witness = draw_witness(wrng, steps, rate)
        w_time, w_used, w_left, w_cost, w_ok = values(witness)
        if w_ok and (
            w_time < time - 0.05 or w_used < used - 0.05 or any(w_left[a] > left[a] + 0.05 for a in left)
        ):
            break
    else:  # pragma: no cover - every boarding made express is such a witness
        witness = [("express" if k == "board" else m) for (k, _), m in zip(kinds, own, strict=True)]
        w_time, w_used, w_left, w_cost, w_ok = values(witness)

    beyond = 0.35 if hard else 0.1
    u_time = draw_toward(wrng, tightness, beyond)
    u_used = draw_toward(wrng, tightness, beyond)
    bounds = {
        "time": bound(time, w_time, u_time, upper=True),
        "used": bound(used, w_used, u_used, upper=True),
    }
    witness_ok = bounds["time"] > w_time + 1e-6 and bounds["used"] > w_used + 1e-6
    goals = [f"(located p{p + 1} {cities[dest[p]]})" for p in range(n_persons)]
    goals.append(f"(< (time-spent) {num(bounds['time'])})")
    goals.append(f"(< (total-fuel-used) {num(bounds['used'])})")
    notes = [f"time {u_time:.3f}", f"total-fuel-used {u_used:.3f}"]
    for a in left:
        u_left = draw_toward(wrng, tightness, beyond)
        b = bound(left[a], w_left[a], u_left, upper=False)
        witness_ok = witness_ok and b < w_left[a] - 1e-6
        goals.append(f"(> (fuel f{a + 1}) {num(b)})")
        notes.append(f"fuel f{a + 1} {u_left:.3f}")
    if hard:
        u_cost = draw_toward(wrng, tightness, beyond)
        b = bound(cost, w_cost, u_cost, upper=True)
        witness_ok = witness_ok and b > w_cost + 1e-6
        goals.append(f"(< (cost) {num(b)})")
        notes.append(f"cost {u_cost:.3f}")

    name = case_name(DOMAIN, size, seed, hard)
    init = [f"(located f{a + 1} {cities[plane_at[a]]})" for a in range(n_planes)]
    init += [f"(located p{p + 1} {cities[origin[p]]})" for p in range(n_persons)]
    for i in range(n_cities):
        for j in range(i + 1, n_cities):
            init.append(
                f"(= (distance {cities[i]} {cities[j]}) {dist[i][j]}) (= (distance {cities[j]} {cities[i]}) {dist[j][i]})"
            )
    for a in range(n_planes):
        f = f"f{a + 1}"
        init.append(f"(= (fuel {f}) {fuel0[a]}) (= (capacity {f}) {capacity[a]}) (= (onboard {f}) 0)")
        init.append(f"(= (cruise-burn {f}) {cruise_burn[a]}) (= (zoom-burn {f}) {zoom_burn[a]})")
        init.append(f"(= (inv-cruise-speed {f}) {inv_cruise[a]}) (= (inv-zoom-speed {f}) {inv_zoom[a]})")
    init += ["(= (total-fuel-used) 0)", "(= (time-spent) 0)", "(= (cost) 0)"]
    left_text = ", ".join(f"fuel f{a + 1} {num(round(v, 4))}" for a, v in left.items())
    comments = (
        f"; Generated by flexrr.generate.zenotravel: {n_persons} passenger(s), {n_cities} cities,"
        f" {n_planes} aircraft, seed {seed}{', hard' if hard else ''}.\n",
        f"; The plan predicts time-spent {num(round(time, 4))}, total-fuel-used {num(round(used, 4))}"
        f"{', ' + left_text if left_text else ''}, cost {cost}.\n",
        f"; Tightness (of the way to the witness): {', '.join(notes)}.\n",
    )
    objects = (
        f"{' '.join(f'f{a + 1}' for a in range(n_planes))} - aircraft\n"
        f"            {' '.join(f'p{p + 1}' for p in range(n_persons))} - person\n"
        f"            {' '.join(cities)} - city)"
    )[:-1]
    problem = problem_document(comments, name, "zeno-travel", objects, init, goals)
    header = f"{name}: {len(steps)} step(s)"
    return Generated(
        name,
        DOMAIN,
        problem,
        plan_text(header, steps),
        size,
        seed,
        hard,
        plan_text(f"{header}, witness", steps, witness) if witness_ok and w_ok else None,
    )
