"""Deterministic greedy plans for IPC-2002 problems that ship without plans (bench-only helper).

Two simple domain-specific generators, good enough to give the benchmark long,
valid plans on the official instances:

* zenotravel-numeric: every misplaced person is fetched by the nearest plane
  (refuelling only when the next leg needs more fuel than the plane holds),
  flown to its goal city and debarked; then every plane flies to its goal.
* driverlog-numeric / driverlog-hard-numeric: one driver takes one truck,
  moves every misplaced package (shortest road routes, BFS), then drives every
  truck with a goal there, and finally every driver walks (shortest footpath
  route) to its goal.

The generators only read the grounded task (init atoms, static values, goal);
:func:`make_plan` then checks the plan with flexrr's predictor and returns
``None`` when it is not valid (or the greedy method does not apply).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from itertools import pairwise

from flexrr.lang.planfile import parse_plan_text
from flexrr.simulate.predict import Status, predict
from flexrr.task.plan import bind_plan
from flexrr.task.task import Task


class NoPlan(Exception):
    """The greedy method cannot produce a plan for this problem."""


def _facts(task: Task) -> list[tuple[str, ...]]:
    return [tuple(a[1:-1].split()) for a in task.atom_names(task.init)]


def _goal_facts(task: Task) -> list[tuple[str, ...]]:
    return [tuple(task.atoms[i][1:-1].split()) for i in sorted(task.goal.pos)]


def _objects_of(task: Task, type_name: str) -> list[str]:
    return sorted(o for o, t in task.problem.objects if t == type_name)


def _static(task: Task, name: str, *args: str) -> float:
    value = task.static_values.get(f"({name} {' '.join(args)})")
    if value is None:
        raise NoPlan(f"({name} {' '.join(args)}) is undefined")
    return value


def zenotravel(task: Task) -> list[str]:
    planes = _objects_of(task, "aircraft")
    persons = _objects_of(task, "person")
    where: dict[str, str] = {}
    for fact in _facts(task):
        if fact[0] == "at":
            where[fact[1]] = fact[2]
    goal = {f[1]: f[2] for f in _goal_facts(task) if f[0] == "at"}
    fuel = {}
    for p in planes:
        value = task.value(task.init, f"(fuel {p})")
        if value is None:
            raise NoPlan(f"(fuel {p}) is undefined")
        fuel[p] = value
    steps: list[str] = []

    def fly(plane: str, to: str) -> None:
        here = where[plane]
        if here == to:
            return
        need = _static(task, "distance", here, to) * _static(task, "slow-burn", plane)
        if fuel[plane] < need:
            capacity = _static(task, "capacity", plane)
            if capacity < need:
                raise NoPlan(f"{plane} cannot fly {here} -> {to} even when full")
            steps.append(f"(refuel {plane} {here})")
            fuel[plane] = capacity
        steps.append(f"(fly {plane} {here} {to})")
        fuel[plane] -= need
        where[plane] = to

    for person in persons:
        target = goal.get(person)
        if target is None or where[person] == target:
            continue
        start = where[person]
        plane = min(planes, key=lambda a: (_static(task, "distance", where[a], start), a))
        fly(plane, start)
        steps.append(f"(board {person} {plane} {start})")
        fly(plane, target)
        steps.append(f"(debark {person} {plane} {target})")
        where[person] = target
    for plane in planes:
        if plane in goal:
            fly(plane, goal[plane])
    return steps


def _route(graph: dict[str, list[str]], start: str, end: str) -> list[str]:
    """The shortest route (fewest edges) from ``start`` to ``end``, both included; BFS in name order."""
    previous: dict[str, str | None] = {start: None}
    queue = deque([start])
    while queue:
        node = queue.popleft()
        if node == end:
            break
        for nxt in graph.get(node, ()):
            if nxt not in previous:
                previous[nxt] = node
                queue.append(nxt)
    if end not in previous:
        raise NoPlan(f"no route {start} -> {end}")
    route = [end]
    while (back := previous[route[-1]]) is not None:
        route.append(back)
    return route[::-1]


def driverlog(task: Task) -> list[str]:
    drivers = _objects_of(task, "driver")
    trucks = _objects_of(task, "truck")
    links: dict[str, list[str]] = {}
    paths: dict[str, list[str]] = {}
    where: dict[str, str] = {}
    driving: dict[str, str] = {}  # driver -> truck
    for fact in _facts(task):
        if fact[0] == "link":
            links.setdefault(fact[1], []).append(fact[2])
        elif fact[0] == "path":
            paths.setdefault(fact[1], []).append(fact[2])
        elif fact[0] == "at":
            where[fact[1]] = fact[2]
        elif fact[0] == "driving":
            driving[fact[1]] = fact[2]
    for graph in (links, paths):
        for nexts in graph.values():
            nexts.sort()
    goal = {f[1]: f[2] for f in _goal_facts(task) if f[0] == "at"}
    if not drivers or not trucks:
        raise NoPlan("no driver or no truck")
    steps: list[str] = []

    def disembark(driver: str) -> None:
        truck = driving.pop(driver)
        steps.append(f"(disembark-truck {driver} {truck} {where[truck]})")
        where[driver] = where[truck]

    def walk(driver: str, to: str) -> None:
        route = _route(paths, where[driver], to)
        for a, b in pairwise(route):
            steps.append(f"(walk {driver} {a} {b})")
        where[driver] = to

    def take(driver: str, truck: str) -> None:
        """Put ``driver`` at the wheel of ``truck``."""
        if driving.get(driver) == truck:
            return
        if driver in driving:
            disembark(driver)
        for other, t in list(driving.items()):
            if t == truck:
                disembark(other)
        walk(driver, where[truck])
        steps.append(f"(board-truck {driver} {truck} {where[truck]})")
        driving[driver] = truck

    def drive(driver: str, truck: str, to: str) -> None:
        route = _route(links, where[truck], to)
        for a, b in pairwise(route):
            steps.append(f"(drive-truck {truck} {a} {b} {driver})")
        where[truck] = to

    driver, truck = drivers[0], trucks[0]
    packages = _objects_of(task, "obj")
    for package in packages:
        target = goal.get(package)
        if target is None or where[package] == target:
            continue
        take(driver, truck)
        drive(driver, truck, where[package])
        steps.append(f"(load-truck {package} {truck} {where[package]})")
        drive(driver, truck, target)
        steps.append(f"(unload-truck {package} {truck} {target})")
        where[package] = target
    for t in trucks:
        if t in goal and where[t] != goal[t]:
            take(driver, t)
            drive(driver, t, goal[t])
    for d in drivers:
        if d in driving:
            disembark(d)
        if d in goal:
            walk(d, goal[d])
    return steps


GENERATORS: dict[str, Callable[[Task], list[str]]] = {
    "zenotravel-numeric": zenotravel,
    "driverlog-numeric": driverlog,
    "driverlog-hard-numeric": driverlog,
}


def make_plan(domain_folder: str, task: Task) -> tuple[str | None, str]:
    """A valid plan text for ``task`` (checked with flexrr's predictor), or ``(None, reason)``."""
    generator = GENERATORS.get(domain_folder)
    if generator is None:
        return None, "no plan generator for this domain"
    try:
        steps = generator(task)
    except NoPlan as exc:
        return None, str(exc)
    text = "".join(s + "\n" for s in steps)
    plan = bind_plan(task, parse_plan_text(text, "<greedy>"), "<greedy>")
    result = predict(task, plan)
    if result.status is not Status.VALID:
        reason = result.failure.describe() if result.failure else result.status.value
        return None, f"greedy plan not valid: {reason}"
    if not plan:
        return None, "goal already true in the initial state"
    return text, ""
