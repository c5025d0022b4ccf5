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
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from queue import Empty
from typing import Any

from flexrr.deadline import Deadline, OutOfTime, deadline_of
from flexrr.recon.backends import DEFAULT_BACKEND, Backend, registry
from flexrr.recon.dmap import Dmap, DmapInstance
from flexrr.recon.explain import step_conflict
from flexrr.recon.result import Answer, BackendAnswer, Objective, ReconResult, Request
from flexrr.simulate.predict import Status, predict, predicted_trace, rss_of_changes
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
    deadline = request.deadline
    _preload(names)
    ctx = mp.get_context("fork")
    queue: Any = ctx.Queue()
    procs = []
    # the workers stop a little early, so that their answers are in before the portfolio's budget ends
    inner = replace(request, deadline=deadline.within(0.95 * deadline.left() - 0.02))
    for name in names:
        proc = ctx.Process(target=_worker, args=(name, instance, inner, queue), daemon=True)
        proc.start()
        procs.append(proc)
    best: tuple[BackendAnswer, str] | None = None
    pending = len(procs)
    wants_optimum = request.minimal_change or request.objective is not None
    try:
        while pending and not deadline.expired():
            try:
                answer, name = queue.get(timeout=max(0.001, deadline.left()))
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


def reserve_task(task: Task, trace: Sequence[State], factors: Sequence[float]) -> Task | None:
    """``task`` with its linear numeric inequality goals tightened by a reserve for the noise of the steps left.

    ``trace`` is the plan's predicted states from now to its end, ``factors``
    one number per goal of ``task.goal.numeric``. Goal ``k``, ``e < 0``,
    becomes ``e + factors[k]·sqrt(Σ δ²) < 0`` (``e > 0`` likewise), the δ
    being the changes of ``e`` along ``trace``: if each change comes out
    with an independent relative error of standard deviation σ, the reserve
    is ``factors[k] / σ`` standard deviations of what the errors add up to,
    and it shrinks as the steps run out. ``None`` when no goal is tightened.
    """
    numeric = []
    tightened = False
    for condition, factor in zip(task.goal.numeric, factors, strict=True):
        e = condition.expr
        if factor > 0 and condition.op != "=" and isinstance(e, x.Linear):
            room = factor * rss_of_changes([e.evaluate(s.values) for s in trace])
            if room > 0:
                sign = 1.0 if condition.op in ("<", "<=") else -1.0
                condition = replace(condition, expr=e.plus(x.Linear(sign * room)))
                tightened = True
        numeric.append(condition)
    if not tightened:
        return None
    return replace(task, goal=replace(task.goal, numeric=tuple(numeric)))


#: The reserve is tried in full, then at half and a quarter of it, before none.
RESERVE_LEVELS = (1.0, 0.5, 0.25)


def reserve_level(
    task: Task,
    plan: Plan,
    state: State,
    step: int,
    trace: Sequence[State] | None,
    factors: Sequence[float],
) -> float | None:
    """The largest of :data:`RESERVE_LEVELS` of the reserve ``factors`` that ``plan`` keeps from ``step``.

    ``None`` when it keeps the full reserve (or there is none to keep), 0.0
    when it keeps less than the smallest level. ``trace``: the plan's
    predicted states from ``step`` (computed when ``None``).
    """
    if trace is None:
        trace = predicted_trace(task, plan, state, step)
    for level in RESERVE_LEVELS:
        tight = reserve_task(task, trace, [f * level for f in factors])
        if tight is None or predict(tight, plan, state, step).valid:
            return None if level == RESERVE_LEVELS[0] else level
    return 0.0


def _with_reserve(
    task: Task,
    plan: Plan,
    step: int,
    state: State,
    factors: Sequence[float],
    *,
    deadline: Deadline,
    backend: str | Backend,
    minimal_change: bool,
    objective: tuple[str, x.NumExpr, str] | None,
    most_slack: bool,
) -> ReconResult | None:
    """The reconfiguration with the largest reserve level the plan does not already keep, or ``None``.

    Each level of :data:`RESERVE_LEVELS` above what the plan keeps
    (:func:`reserve_level`), largest first: ReCon is asked for a plan that
    keeps it, which the simulator then checks against the real goals.
    """
    trace = predicted_trace(task, plan, state, step)
    kept = reserve_level(task, plan, state, step, trace, factors)
    if kept is None:
        return None
    for level in (level for level in RESERVE_LEVELS if level > kept):
        tight = reserve_task(task, trace, [f * level for f in factors])
        assert tight is not None  # the plan keeps less than this level, so there is a reserve
        if deadline.expired():
            return None
        spared = reconfigure(
            tight,
            plan,
            step,
            state,
            backend=backend,
            timeout_s=deadline,
            minimal_change=minimal_change,
            objective=objective,
            most_slack=most_slack,
        )
        # the tighter goals imply the real ones; the simulator checks them again all the same
        if (
            spared.status is Answer.RECONFIGURED
            and spared.plan is not None
            and predict(task, spared.plan, state, step).valid
        ):
            detail = f"with {level:g} of the reserve; {spared.detail}".rstrip("; ")
            return replace(spared, detail=detail)
    return None


def _most_slack(
    task: Task,
    plan: Plan,
    instance: DmapInstance,
    final: State,
    state: State,
    answer: BackendAnswer,
    changed: int,
    deadline: Deadline,
) -> tuple[Plan, BackendAnswer] | None:
    """The reconfiguration with at most ``changed`` changes that leaves the goals the most room, if found in time."""
    expression = slack_objective(task, final, state)
    if expression is None or deadline.expired() or answer.assignment is None:
        return None
    request = Request(
        deadline=deadline,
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
    timeout_s: float | Deadline = 30.0,
    minimal_change: bool = True,
    objective: tuple[str, x.NumExpr, str] | None = None,
    dmap: Dmap | None = None,
    most_slack: bool = False,
    reserve: float | Sequence[float] = 0.0,
) -> ReconResult:
    """Solve the DMAP ⟨plan, step, state, G_num⟩ (Def. 11).

    ``objective`` is (direction, expression over the task's fluents, text);
    ``minimal_change`` asks for the fewest changed modalities (the default);
    pass an existing ``dmap`` to reuse the model built for this plan (Alg. 3).
    ``most_slack`` breaks the tie among the fewest-change reconfigurations:
    of those, the one that leaves the numeric goals the most room
    (:func:`slack_objective`), found by the MILP within what is left of the
    budget — the same number of changes, so the same stability, and more
    noise absorbed before the next repair. ``reserve`` (one factor for
    every numeric goal, or one per goal of ``task.goal.numeric``) asks first
    for a reconfiguration that leaves each goal that factor times the
    root-sum-square of the changes the rest of the plan makes to it
    (:func:`reserve_task`), then half and a quarter of that; only when there
    is none, one that meets the goals as they are. With a reserve, a *valid*
    plan that keeps less of it than it could is reconfigured too
    (``RECONFIGURED``); ``ALREADY_VALID`` when no reconfiguration keeps
    more. ``timeout_s`` (seconds from now, or the caller's
    :class:`~flexrr.deadline.Deadline`) covers the whole call: prediction,
    model building, solving and the simulator's check; ``TIMEOUT`` when it
    passes first.
    """
    deadline = deadline_of(timeout_s)
    call = _Call(task, plan, step, state, backend, minimal_change, objective, dmap, most_slack, reserve)
    try:
        return _reconfigure(call, deadline)
    except OutOfTime:
        name = backend if isinstance(backend, str) else backend.name
        return ReconResult(Answer.TIMEOUT, None, name, detail="the budget ran out before an answer")


@dataclass(frozen=True, slots=True)
class _Call:
    """The arguments of one :func:`reconfigure` call."""

    task: Task
    plan: Plan
    step: int
    state: State
    backend: str | Backend
    minimal_change: bool
    objective: tuple[str, x.NumExpr, str] | None
    dmap: Dmap | None
    most_slack: bool
    reserve: float | Sequence[float]


def _reconfigure(call: _Call, deadline: Deadline) -> ReconResult:
    task, plan, step, state, backend = call.task, call.plan, call.step, call.state, call.backend
    minimal_change, objective, most_slack, reserve = (
        call.minimal_change,
        call.objective,
        call.most_slack,
        call.reserve,
    )
    wall0, cpu0 = time.perf_counter(), _cpu()
    backend_name = backend if isinstance(backend, str) else backend.name
    prediction = predict(task, plan, state, step)
    factors = [reserve] * len(task.goal.numeric) if isinstance(reserve, (int, float)) else list(reserve)
    spare = any(f > 0 for f in factors) and prediction.status is not Status.INVALID
    if spare:
        spared = _with_reserve(
            task,
            plan,
            step,
            state,
            factors,
            deadline=deadline,
            backend=backend,
            minimal_change=minimal_change,
            objective=objective,
            most_slack=most_slack,
        )
        if spared is not None:
            return spared
    if prediction.status is Status.VALID:
        return ReconResult(Answer.ALREADY_VALID, plan, backend_name, changed=0)
    if prediction.status is Status.INVALID:
        detail = prediction.failure.describe() if prediction.failure else ""
        return ReconResult(Answer.INVALID, None, backend_name, detail=detail)
    deadline.check()
    model = call.dmap if call.dmap is not None else Dmap(task, plan)
    instance = model.at(step, state)
    # the budget covers the whole call: what the prediction and the model's update took is spent
    deadline.check()
    request = Request(deadline=deadline, minimal_change=minimal_change)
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
        conflict = answer.conflict
        if answer.status is Answer.INFEASIBLE and all(c.startswith("goal:") for c in conflict):
            conflict = step_conflict(instance) or conflict  # name the step that fails first, as smt does
        return ReconResult(answer.status, None, used, conflict=conflict, detail=answer.detail, stats=stats)
    new_plan = apply_assignment(plan, instance, answer.assignment)
    check = predict(task, new_plan, state, step)
    if check.status is not Status.VALID:
        detail = f"backend {used} answered a plan the simulator rejects: {check.failure.describe() if check.failure else ''}"
        return ReconResult(Answer.UNSUPPORTED, None, used, detail=detail, stats=stats)
    changed = _changes(plan, new_plan, step)
    if most_slack and minimal_change and objective is None and answer.optimal:
        roomier = _most_slack(task, plan, instance, check.final_state, state, answer, changed, deadline)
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
