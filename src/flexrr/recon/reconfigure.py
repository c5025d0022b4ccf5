"""ReCon (§6.5, Alg. 4): solve the DMAP with a backend and return a re-checked plan.

:func:`reconfigure` classifies the plan from the observed state first: a
valid plan needs nothing, an invalid one cannot be reconfigured (Def. 10);
only a partially valid plan becomes a DMAP. A backend's answer is turned into
a plan with the new modalities and simulated again before it is returned
(SPEC §3: every repaired plan is re-checked by the simulator).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Callable
from dataclasses import replace
from queue import Empty
from typing import Any

from flexrr.recon.backends import DEFAULT_BACKEND, Backend, registry
from flexrr.recon.dmap import Dmap, DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Objective, ReconResult, Request
from flexrr.simulate.predict import Status, predict
from flexrr.task import expr as x
from flexrr.task.plan import Plan, Step, with_modality
from flexrr.task.task import State, Task

PORTFOLIO = ("search", "milp", "smt")


def objective_over(
    instance: DmapInstance, task: Task, direction: str, expression: x.NumExpr, text: str
) -> Objective:
    """Restate an objective over the task's fluents as one over the instance's final-layer variables.

    A fluent that is not a variable of the instance (the remaining modalities
    cannot change its final value) is replaced by that value.
    """
    fluent_to_var = {f: k for k, f in enumerate(instance.variable_ids)}
    return Objective(direction, x.project(expression, fluent_to_var, instance.fixed_final), text)


def _cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _portfolio(instance: DmapInstance, request: Request, names: tuple[str, ...]) -> tuple[BackendAnswer, str]:
    """Run backends in parallel processes; the first definitive answer wins, the others are stopped.

    The solvers' modules are imported before forking, so that no worker pays
    for importing z3 or HiGHS on its own.
    """
    deadline = time.monotonic() + request.timeout_s
    _preload(names)
    ctx = mp.get_context("fork")
    queue: Any = ctx.Queue()
    procs = []
    # the workers stop a little early, so that their answers are in before the portfolio's budget ends
    inner = replace(request, timeout_s=max(0.0, 0.95 * (deadline - time.monotonic()) - 0.02))
    for name in names:
        proc = ctx.Process(target=_worker, args=(name, instance, inner, queue), daemon=True)
        proc.start()
        procs.append(proc)
    best: tuple[BackendAnswer, str] | None = None
    pending = len(procs)
    wants_optimum = request.minimal_change or request.objective is not None
    try:
        while pending and time.monotonic() < deadline:
            try:
                answer, name = queue.get(timeout=max(0.01, deadline - time.monotonic()))
            except Empty:
                break
            pending -= 1
            definitive = answer.status is Answer.INFEASIBLE or (
                answer.status is Answer.RECONFIGURED and (answer.optimal or not wants_optimum)
            )
            if definitive:
                return answer, name
            if answer.status is Answer.RECONFIGURED and best is None:
                best = (answer, name)
    finally:
        for proc in procs:
            if proc.is_alive():
                proc.kill()
            proc.join(timeout=1)
    if best is not None:
        return best
    return BackendAnswer(Answer.TIMEOUT, detail="no backend answered within the budget"), "portfolio"


def _preload(names: tuple[str, ...]) -> None:
    if "smt" in names:
        import z3  # noqa: F401
    if "milp" in names:
        import highspy  # noqa: F401
        import numpy  # noqa: F401


def _worker(name: str, instance: DmapInstance, request: Request, queue: Any) -> None:
    try:
        answer = registry()[name].solve(instance, request)
    except Exception as exc:  # a backend's failure must not hang the portfolio
        answer = BackendAnswer(Answer.UNSUPPORTED, detail=f"{type(exc).__name__}: {exc}")
    queue.put((answer, name))


def solve_instance(
    instance: DmapInstance, request: Request, backend: str | Backend
) -> tuple[BackendAnswer, str]:
    """Answer a DMAP instance with a backend name, ``portfolio``, or a backend object."""
    if not isinstance(backend, str):
        return backend.solve(instance, request), backend.name
    if backend == "portfolio":
        return _portfolio(instance, request, PORTFOLIO)
    backends = registry()
    if backend not in backends:
        raise ValueError(f"unknown backend '{backend}' (known: {', '.join([*backends, 'portfolio'])})")
    return backends[backend].solve(instance, request), backend


def apply_assignment(plan: Plan, instance: DmapInstance, assignment: tuple[int, ...]) -> Plan:
    """The plan with steps ``instance.start..`` in the modalities of ``assignment``."""
    steps: list[Step] = list(plan[: instance.start])
    for offset, j in enumerate(assignment):
        step = plan[instance.start + offset]
        steps.append(with_modality(step, instance.choices[offset][j].name))
    return tuple(steps)


def room_objective(task: Task, scale: Callable[[x.NumCondition], float | None]) -> x.Linear | None:
    """Σ over the numeric goals ``e < 0`` / ``e > 0`` of ``±e / scale(goal)``, to minimise: their room, summed.

    Equalities, non-linear goals and goals whose scale is ``None`` or zero
    are left out; ``None`` when no goal is left.
    """
    total = x.Linear(0.0)
    for condition in task.goal.numeric:
        e = condition.expr
        if condition.op == "=" or not isinstance(e, x.Linear):
            continue
        s = scale(condition)
        if s is None or not s > 1e-9:
            continue
        sign = 1.0 if condition.op in ("<", "<=") else -1.0
        total = total.plus(e.scaled(sign / s))
    return total if total.terms else None


def slack_objective(task: Task, final: State, now: State) -> x.Linear | None:
    """:func:`room_objective` with each goal's room relative to how much the plan moves it from ``now`` to ``final``."""
    return room_objective(task, lambda c: abs(c.expr.evaluate(final.values) - c.expr.evaluate(now.values)))


def _most_slack(
    task: Task,
    plan: Plan,
    instance: DmapInstance,
    final: State,
    state: State,
    answer: BackendAnswer,
    changed: int,
    deadline: float,
) -> tuple[Plan, BackendAnswer] | None:
    """The reconfiguration with at most ``changed`` changes that leaves the goals the most room, if found in time."""
    expression = slack_objective(task, final, state)
    left = deadline - time.perf_counter()
    if expression is None or left <= 0 or answer.assignment is None:
        return None
    request = Request(
        timeout_s=left,
        minimal_change=False,
        objective=objective_over(instance, task, "minimize", expression, "slack"),
        start=answer.assignment,
        max_changes=changed,
    )
    roomier, _ = solve_instance(instance, request, "milp")
    if roomier.status is not Answer.RECONFIGURED or roomier.assignment is None:
        return None
    new_plan = apply_assignment(plan, instance, roomier.assignment)
    if not predict(task, new_plan, state, instance.start).valid:
        return None
    return new_plan, replace(answer, assignment=roomier.assignment)


def _changes(plan: Plan, new_plan: Plan, step: int) -> int:
    return sum(
        1 for a, b in zip(plan[step:], new_plan[step:], strict=True) if a.modality.name != b.modality.name
    )


def reconfigure(
    task: Task,
    plan: Plan,
    step: int,
    state: State,
    *,
    backend: str | Backend = DEFAULT_BACKEND,
    timeout_s: float = 30.0,
    minimal_change: bool = True,
    objective: tuple[str, x.NumExpr, str] | None = None,
    dmap: Dmap | None = None,
    most_slack: bool = False,
) -> ReconResult:
    """Solve the DMAP ⟨plan, step, state, G_num⟩ (Def. 11).

    ``objective`` is (direction, expression over the task's fluents, text);
    ``minimal_change`` asks for the fewest changed modalities (the default);
    pass an existing ``dmap`` to reuse the model built for this plan (Alg. 3).
    ``most_slack`` breaks the tie among the fewest-change reconfigurations:
    of those, the one that leaves the numeric goals the most room
    (:func:`slack_objective`), found by the MILP within what is left of the
    budget — the same number of changes, so the same stability, and more
    noise absorbed before the next repair.
    """
    wall0, cpu0 = time.perf_counter(), _cpu()
    backend_name = backend if isinstance(backend, str) else backend.name
    prediction = predict(task, plan, state, step)
    if prediction.status is Status.VALID:
        return ReconResult(Answer.ALREADY_VALID, plan, backend_name, changed=0)
    if prediction.status is Status.INVALID:
        detail = prediction.failure.describe() if prediction.failure else ""
        return ReconResult(Answer.INVALID, None, backend_name, detail=detail)
    model = dmap if dmap is not None else Dmap(task, plan)
    instance = model.at(step, state)
    # the budget covers the whole call: what the prediction and the model's update took is spent
    left = max(0.0, timeout_s - (time.perf_counter() - wall0))
    request = Request(timeout_s=left, minimal_change=minimal_change)
    if objective is not None:
        direction, expression, text = objective
        request = replace(request, objective=objective_over(instance, task, direction, expression, text))
    solve0 = time.perf_counter()
    answer, used = solve_instance(instance, request, backend)
    solve_s = time.perf_counter() - solve0
    stats: dict[str, float | int] = {
        **instance.stats.as_json(),
        "solve_s": solve_s,
        "wall_s": time.perf_counter() - wall0,
        "cpu_s": _cpu() - cpu0,
        "nodes": answer.nodes,
    }
    if answer.status is not Answer.RECONFIGURED or answer.assignment is None:
        return ReconResult(
            answer.status, None, used, conflict=answer.conflict, detail=answer.detail, stats=stats
        )
    new_plan = apply_assignment(plan, instance, answer.assignment)
    check = predict(task, new_plan, state, step)
    if check.status is not Status.VALID:
        detail = f"backend {used} answered a plan the simulator rejects: {check.failure.describe() if check.failure else ''}"
        return ReconResult(Answer.UNSUPPORTED, None, used, detail=detail, stats=stats)
    changed = _changes(plan, new_plan, step)
    if most_slack and minimal_change and objective is None and answer.optimal:
        roomier = _most_slack(
            task, plan, instance, check.final_state, state, answer, changed, wall0 + timeout_s
        )
        if roomier is not None:
            new_plan, answer = roomier
            used = f"{used}+milp"
            changed = _changes(plan, new_plan, step)
    return ReconResult(
        Answer.RECONFIGURED,
        new_plan,
        used,
        changed=changed,
        optimal=answer.optimal,
        objective_value=answer.objective_value,
        detail=answer.detail,
        stats=stats,
    )
