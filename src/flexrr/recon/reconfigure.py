"""ReCon (§6.5, Alg. 4) as named stages: classify, then the policy, which has the solving stage answer.

:func:`reconfigure` classifies the plan from the observed state first: a
valid plan needs nothing, an invalid one cannot be reconfigured (Def. 10);
only a partially valid plan becomes a DMAP — and, with a reserve, a valid
plan that keeps less of it than it could. :mod:`flexrr.recon.policy` decides
what to ask (reserve levels, the most-slack tie-break) and
:mod:`flexrr.recon.solve` asks a backend and has the simulator check the
answer (SPEC §3: every repaired plan is re-checked).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypedDict, Unpack

from flexrr.clock import Stopwatch
from flexrr.deadline import Deadline, OutOfTime, deadline_of
from flexrr.recon.backends import DEFAULT_BACKEND, Backend, resolve
from flexrr.recon.dmap import Dmap
from flexrr.recon.policy import (
    RESERVE_LEVELS,
    Case,
    Policy,
    fewest,
    objective_over,
    reserve_level,
    reserve_task,
    room_objective,
    slack_objective,
    with_reserve,
)
from flexrr.recon.result import Answer, Objective, ReconResult
from flexrr.recon.solve import apply_assignment, solve_instance
from flexrr.simulate.predict import Prediction, Status, predict
from flexrr.task import expr as x
from flexrr.task.features import refuse_compound
from flexrr.task.plan import Plan
from flexrr.task.task import State, Task

__all__ = [
    "DEFAULTS",
    "RESERVE_LEVELS",
    "Options",
    "apply_assignment",
    "classify",
    "objective_over",
    "reconfigure",
    "reserve_level",
    "reserve_task",
    "room_objective",
    "slack_objective",
    "solve_instance",
]


def classify(prediction: Prediction, plan: Plan, backend: str) -> ReconResult | None:
    """The answer without a DMAP: ``ALREADY_VALID`` or ``INVALID`` (Def. 10); ``None`` for a partially valid plan."""
    if prediction.status is Status.VALID:
        return ReconResult(Answer.ALREADY_VALID, plan, backend, changed=0)
    if prediction.status is Status.INVALID:
        detail = prediction.failure.describe() if prediction.failure else ""
        return ReconResult(Answer.INVALID, None, backend, detail=detail)
    return None


class Options(TypedDict, total=False):
    """What :func:`reconfigure` may be asked, by keyword (the defaults in :data:`DEFAULTS`)."""

    backend: str | Backend
    timeout_s: float | Deadline
    minimal_change: bool
    objective: Objective | tuple[str, x.NumExpr, str] | None
    most_slack: bool
    reserve: float | Sequence[float]


#: The options of :func:`reconfigure` when not given.
DEFAULTS: Options = {
    "backend": DEFAULT_BACKEND,
    "timeout_s": 30.0,
    "minimal_change": True,
    "objective": None,
    "most_slack": False,
    "reserve": 0.0,
}


def reconfigure(
    task: Task,
    plan: Plan,
    step: int,
    state: State,
    *,
    dmap: Dmap | None = None,
    prediction: Prediction | None = None,
    **options: Unpack[Options],
) -> ReconResult:
    """Solve the DMAP ⟨plan, step, state, G_num⟩ (Def. 11).

    ``objective`` is an :class:`~flexrr.recon.result.Objective` (or its
    (direction, expression, text)) over the task's fluents;
    ``minimal_change`` asks for the fewest changed modalities (the default).
    Pass the ``dmap`` built for this plan (Alg. 3) and its ``prediction``
    from ``step`` (with its trace when there is a reserve) to reuse them.
    ``most_slack`` breaks the tie among the fewest-change reconfigurations:
    of those, the one that leaves the numeric goals the most room
    (:func:`~flexrr.recon.policy.slack_objective`), within what is left of
    the budget — the same number of changes, so the same stability, and
    more noise absorbed before the next repair. ``reserve`` (one factor for
    every numeric goal, or one per goal of ``task.goal.numeric``) asks first
    for a reconfiguration that leaves each goal that factor times the
    root-sum-square of the changes the rest of the plan makes to it
    (:func:`~flexrr.recon.policy.reserve_task`), then half and a quarter of
    that; only when there is none, one that meets the goals as they are.
    With a reserve, a *valid* plan that keeps less of it than it could is
    reconfigured too (``RECONFIGURED``); ``ALREADY_VALID`` when no
    reconfiguration keeps more. ``timeout_s`` (seconds from now, or the
    caller's :class:`~flexrr.deadline.Deadline`) covers the whole call:
    prediction, model building, solving and the simulator's check;
    ``TIMEOUT`` when it passes first. The first call in a process imports the
    backend's solver (z3, HiGHS: 0.05-0.2 s) inside that budget, and only if
    the time left pays for it; a caller with tight budgets calls
    :func:`flexrr.recon.backends.preload` once ahead.
    """
    refuse_compound(task, plan, "ReCon")
    clock = Stopwatch()
    asked: Options = {**DEFAULTS, **options}
    deadline = deadline_of(asked["timeout_s"])
    chosen = resolve(asked["backend"])
    objective = asked["objective"]
    if isinstance(objective, tuple):
        objective = Objective(*objective)
    reserve = asked["reserve"]
    factors = [reserve] * len(task.goal.numeric) if isinstance(reserve, (int, float)) else list(reserve)
    policy = Policy(chosen, asked["minimal_change"], objective, asked["most_slack"], tuple(factors))
    try:
        if prediction is None or (policy.spares and prediction.trace is None):
            prediction = predict(task, plan, state, step, trace=policy.spares)
        case = Case(task, plan, step, state, prediction, dmap)
        if policy.spares and prediction.status is not Status.INVALID:
            spared = with_reserve(case, policy, deadline)
            if spared is not None:
                return spared
        known = classify(prediction, plan, chosen.name)
        if known is not None:
            return known
        return fewest(case, task, policy, deadline, clock)
    except OutOfTime:
        return ReconResult(Answer.TIMEOUT, None, chosen.name, detail="the budget ran out before an answer")
