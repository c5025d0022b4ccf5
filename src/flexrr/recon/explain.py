"""Which step's condition makes a DMAP infeasible: the first one that fails under every modality.

A bounds argument (the search's goal bounds, the MILP's interval propagation)
proves a DMAP infeasible by the goal, while what fails first when the plan runs
is often a step's precondition — step 5's ``(>= (fuel f1) ...)`` under both of
its modalities, before the goal ``(> (fuel f1) 0)`` is reached. This module
propagates the range each variable can take, layer by layer, over every
modality that can still run, and names the first step none of whose modalities
can run, as the smt backend's unsat core does: ``step 5 @zoom: (>= ...)``, one
entry per modality.
"""

from __future__ import annotations

from collections.abc import Sequence

from flexrr.recon.dmap import Choice, Condition, DmapInstance
from flexrr.task import expr as x

Interval = tuple[float, float]
_UNKNOWN: Interval = (-float("inf"), float("inf"))


def _range(e: x.NumExpr, box: Sequence[Interval]) -> Interval:
    """The range of ``e`` over ``box``; unbounded for a non-linear expression."""
    if not isinstance(e, x.Linear):
        return _UNKNOWN
    lo = hi = e.const
    for v, c in e.terms:
        a, b = c * box[v][0], c * box[v][1]
        lo, hi = lo + min(a, b), hi + max(a, b)
    if lo != lo or hi != hi:  # inf - inf: nothing known
        return _UNKNOWN
    return lo, hi


def _cannot_hold(cond: Condition, box: Sequence[Interval], tol: float) -> bool:
    """Whether ``cond`` fails at every point of ``box``."""
    lo, hi = _range(cond.expr, box)
    op = cond.op
    if op == ">=":
        return hi < -tol
    if op == ">":
        return hi <= tol
    if op == "<=":
        return lo > tol
    if op == "<":
        return lo >= -tol
    return lo > tol or hi < -tol


def _blocker(choice: Choice, box: Sequence[Interval], tol: float) -> Condition | None:
    return next((c for c in choice.conditions if _cannot_hold(c, box, tol)), None)


def step_conflict(inst: DmapInstance) -> tuple[str, ...]:
    """The conditions of the first step that no modality can satisfy, one per modality; ``()`` if none."""
    if any(v != v for v in inst.initial):
        return ()
    box: list[Interval] = [(v, v) for v in inst.initial]
    tol = inst.tolerance
    for k, options in enumerate(inst.choices):
        runnable: list[Choice] = []
        blocked: list[str] = []
        for choice in options:
            cond = _blocker(choice, box, tol)
            if cond is None:
                runnable.append(choice)
            else:
                blocked.append(f"step {inst.start + k} @{choice.name}: {cond.text}")
        if not runnable:
            return tuple(blocked)
        changed = sorted({v for choice in runnable for v, _ in choice.effects})
        new = list(box)
        for v in changed:
            ranges = [_range(dict(c.effects).get(v, x.Linear(0.0, ((v, 1.0),))), box) for c in runnable]
            new[v] = (min(r[0] for r in ranges), max(r[1] for r in ranges))
        box = new
    return ()
