"""What the event log records of the resources' bounds, so that a run's report needs only the log.

A numeric condition ``e ⋈ 0`` (a goal or a precondition) is logged as its
text, its comparison and, when ``e`` is linear in the dynamic fluents, its
constant and coefficients: ``{"condition": "(> (power r1) 300)", "op": ">",
"const": -300.0, "terms": {"(power r1)": 1.0}}``. The report evaluates it on
any logged state. The predicted values of the tracked fluents (those a
numeric goal or precondition reads) are logged from the step of an impasse
to the plan's end, before and after each repair; the failing condition of an
impasse with its value where the prediction fails; and, with the reserve
on, the room each goal keeps in reserve.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from flexrr.simulate.predict import Failure, rss_of_changes
from flexrr.task import expr as x
from flexrr.task.plan import Plan
from flexrr.task.task import State, Task


def condition_json(task: Task, cond: x.NumCondition) -> dict[str, object]:
    """A numeric condition as the log records it (``terms`` only when it is linear)."""
    out: dict[str, object] = {"condition": cond.text, "op": cond.op}
    if isinstance(cond.expr, x.Linear):
        out["const"] = cond.expr.const
        out["terms"] = {task.fluents[fid]: coef for fid, coef in cond.expr.terms}
    return out


def goal_json(task: Task) -> list[dict[str, object]]:
    """The numeric goal, one condition per entry."""
    return [condition_json(task, c) for c in task.goal.numeric]


def tracked_fluents(task: Task) -> tuple[int, ...]:
    """The dynamic fluents a numeric goal or a numeric precondition of some action reads, by id."""
    ids: set[int] = set()
    for cond in task.goal.numeric:
        ids |= cond.expr.fluents()
    for action in task.actions:
        for modality in action.modalities:
            for cond in modality.preconditions:
                ids |= cond.expr.fluents()
    return tuple(sorted(ids))


def _value(v: float) -> float | None:
    return v if math.isfinite(v) else None


def predicted_json(
    task: Task, trace: Sequence[State], tracked: Sequence[int]
) -> dict[str, list[float | None]]:
    """The tracked fluents' predicted values along ``trace`` (``None`` where undefined)."""
    return {task.fluents[fid]: [_value(s.values[fid]) for s in trace] for fid in tracked}


def failure_values(
    task: Task, plan: Plan, trace: Sequence[State], start: int, failure: Failure
) -> dict[str, object] | None:
    """The failing numeric condition of a prediction from step ``start``, evaluated where it fails.

    ``{"expr": e, ...condition_json}``: ``e`` is the value of lhs − rhs in the
    predicted state before the failing step (the final state for the goal).
    ``None`` for a propositional failure or one the trace does not reach.
    """
    if failure.kind != "numeric":
        return None
    if failure.step is None:
        conditions: Sequence[x.NumCondition] = task.goal.numeric
        at = len(trace) - 1
    else:
        conditions = plan[failure.step].modality.preconditions
        at = failure.step - start
    if not 0 <= at < len(trace):
        return None
    for cond in conditions:
        if cond.text == failure.condition:
            return {**condition_json(task, cond), "expr": _value(cond.expr.evaluate(trace[at].values))}
    return None


def reserve_room(task: Task, trace: Sequence[State], factors: Sequence[float]) -> list[float | None]:
    """Per numeric goal, the room the reserve asks of it over ``trace`` (``None``: the goal has no reserve)."""
    rooms: list[float | None] = []
    for cond, factor in zip(task.goal.numeric, factors, strict=True):
        e = cond.expr
        if factor > 0 and cond.op != "=" and isinstance(e, x.Linear):
            rooms.append(_value(factor * rss_of_changes([e.evaluate(s.values) for s in trace])))
        else:
            rooms.append(None)
    return rooms
