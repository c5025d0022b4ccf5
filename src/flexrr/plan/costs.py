"""Resource budgets: the goal's bounds on monotone resources, and what each operator spends of them.

A goal condition whose expression no operator can raise — ``(< (time) 50)``
when every action only adds time, ``(> (power r1) 100)`` when power is only
consumed — is a *budget*: its slack at the start (``50 - time``) is all the
plan may spend, and once spent it is gone. The relaxation the heuristics use
cannot see a budget (a condition that holds now holds for ever), so plain
search returns plans that overspend. Costing each operator by the fraction
of every budget it spends makes the heuristics prefer short, frugal routes
and cheap modalities; it is what the skeleton search of
:mod:`flexrr.plan.planner` optimises greedily.

Consumption that depends on the state (fuel burnt ∝ the truck's load, a
transmission ∝ the data stored) is evaluated in the start state: a
heuristic estimate, never used to prune.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from flexrr.deadline import Deadline
from flexrr.plan.heuristic import PlanningGoal
from flexrr.plan.relaxed import RelaxedTask
from flexrr.task.expr import EffectOp, apply_effects
from flexrr.task.task import State

#: The cost of an operator that spends no budget, relative to a whole budget.
EPSILON = 1e-3


@dataclass(frozen=True, slots=True)
class Budgets:
    """The goal's budget forms (ids of ≥-forms that can only decrease) and their slack at the start."""

    forms: tuple[int, ...]
    slack: tuple[float, ...]

    def __bool__(self) -> bool:
        return bool(self.forms)


def likely_directions(
    relaxed: RelaxedTask, values: Sequence[float], deadline: Deadline | None = None
) -> tuple[list[bool], list[bool]]:
    """Which fluents operators raise and lower: :meth:`RelaxedTask.directions`, sharpened by a guess.

    Where the sound analysis cannot sign a state-dependent change, its sign
    in ``values`` is taken for its sign everywhere (fuel burnt at a rate
    that grows with the load is taken to be burnt, never refunded). That is
    good enough to choose what to cost; nothing is pruned with it. An
    assignment, or a change that is zero or undefined in ``values``, may go
    either way.
    """
    sound_up, sound_down = relaxed.directions(values, deadline)
    up, down = relaxed.increment_directions()
    for op in (deadline or Deadline.none()).ticking(relaxed.operators):
        for e in op.modality.effects:
            if e.target not in op.complex_targets:
                continue
            v = e.expr.evaluate(values)
            if e.op in (EffectOp.INCREASE, EffectOp.DECREASE) and not math.isnan(v) and v != 0:
                if (v > 0) == (e.op == EffectOp.INCREASE):
                    up[e.target] = True
                else:
                    down[e.target] = True
            else:
                up[e.target] = down[e.target] = True
    return (
        [a and b for a, b in zip(up, sound_up, strict=True)],
        [a and b for a, b in zip(down, sound_down, strict=True)],
    )


def budgets(
    relaxed: RelaxedTask, goal: PlanningGoal, values: Sequence[float], deadline: Deadline | None = None
) -> Budgets:
    """The goal forms that operators seem only to lower from ``values`` (:func:`likely_directions`)."""
    up, down = likely_directions(relaxed, values, deadline)
    forms: list[int] = []
    slack: list[float] = []
    for f in dict.fromkeys(goal.forms):
        if relaxed.can_only_decrease(f, up, down):
            expr, _ = relaxed.forms[f]
            v = expr.evaluate(values)
            forms.append(f)
            slack.append(v if not math.isnan(v) else 0.0)
    return Budgets(tuple(forms), tuple(slack))


def _scales(spend: Budgets, weights: Sequence[float] | None) -> list[float]:
    """Per budget: its weight (default 1) over its slack, the cost of spending one unit of it."""
    if weights is None:
        weights = [1.0] * len(spend.forms)
    return [w / max(s, 1e-9) for w, s in zip(weights, spend.slack, strict=True)]


def operator_costs(
    relaxed: RelaxedTask,
    spend: Budgets,
    values: Sequence[float],
    epsilon: float = EPSILON,
    weights: Sequence[float] | None = None,
) -> list[float]:
    """Per operator: ``epsilon`` plus the fraction of each budget one application spends (from ``values``).

    ``weights`` (one per budget, default 1) scale the fractions. Operators
    with the same numeric effects get the same cost, as the relaxation's
    achiever groups require.
    """
    exprs = [relaxed.forms[f][0] for f in spend.forms]
    before = [e.evaluate(values) for e in exprs]
    scale = _scales(spend, weights)
    by_group: dict[int, float] = {}
    costs: list[float] = []
    for op in relaxed.operators:
        group = relaxed.group_of[op.index]
        cost = by_group.get(group)
        if cost is None:
            cost = epsilon
            if op.modality.effects and exprs:
                after = apply_effects(values, op.modality.effects)
                for e, b, k in zip(exprs, before, scale, strict=True):
                    spent = b - e.evaluate(after)
                    if spent > 0 and not math.isnan(spent):
                        cost += spent * k
            by_group[group] = cost
        costs.append(cost)
    return costs


def spending(
    relaxed: RelaxedTask,
    spend: Budgets,
    epsilon: float = EPSILON,
    weights: Sequence[float] | None = None,
) -> Callable[[State, State, int], float]:
    """``cost(before, after, steps)``: what ``steps`` steps from ``before`` to ``after`` really spent.

    The same units as :func:`operator_costs` (``epsilon`` per step plus the
    weighted fractions of each budget), but from the states themselves, so a
    truck's fuel is costed at its load.
    """
    exprs = [relaxed.forms[f][0] for f in spend.forms]
    terms = list(zip(exprs, _scales(spend, weights), strict=True))

    def cost(before: State, after: State, steps: int) -> float:
        total = steps * epsilon
        for e, k in terms:
            spent = e.evaluate(before.values) - e.evaluate(after.values)
            if spent > 0:
                total += spent * k
        return total

    return cost
