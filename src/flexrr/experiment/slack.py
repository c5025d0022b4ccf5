"""§7.2 bounds with slack: re-draw a generated case's noised goals so that a known repair survives the noise.

The generators (App. B) place every numeric goal between what the plan
reaches and what a barely better *witness* reaches — made for the §7.3
scaling suites, where ReCon solves one DMAP from step 0 and no noise
follows. Under the §7.2 run-time noise those bounds leave the witness (and
any reconfiguration near it) a margin the noise eats: a fraction of a
percent on the resource the witness trades away (zoom is faster and burns
more), so half of FLEX-RR's failures in a full run of such a suite were the
goal becoming *unreachable* from the observed state — no repair of any kind
existed, the situation §7.2 leaves out ("we have not taken into account
situations where the plan became invalid").

:func:`with_slack` gives a case the thesis' kind of bounds (App. B: time and
resources "estimated" from the action model, with room to spare):

1. the **witness** is the reconfiguration at step 0 that leaves the noised
   goals the most room, each counted in standard deviations of the noise
   (ReCon's MILP minimising :func:`flexrr.recon.reconfigure.room_objective`
   under the generator's goals); a case without one (a goal drawn past
   every reconfiguration) is passed over;
2. every numeric goal ``(< f B)`` / ``(> f B)`` on a fluent the noise
   perturbs is re-drawn: its *edge* is the witness' end value of ``f`` plus
   :data:`SLACK_SIGMAS` standard deviations of what the noise adds to ``f``
   along the witness (``level · sqrt(Σ δ²)`` over the witness' changes δ of
   ``f``), and the bound lies a fraction ``v`` (drawn in
   :data:`STRICTNESS`, seeded by the case) of the way from that edge to the
   plan's value — at the edge when the plan is within it. Goals on fluents
   the noise does not touch (the rover's communication cost and
   information loss, the aircraft's fuel left) keep the generator's bounds;
3. the case is kept only when the plan misses a new bound — it is
   **partially valid at step 0** (App. B.1's "directly at the beginning of
   the execution") — and the witness meets them all.

The new bounds travel in the job as ``{goal index: bound}`` and are applied
again in the worker by :func:`apply_bounds`, so a job stays a small JSON
document.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, replace

from flexrr.generate import Generated
from flexrr.generate._base import rng_for
from flexrr.lang import model as m
from flexrr.lang.planfile import parse_plan_text
from flexrr.lang.write import fluent_text, write_problem
from flexrr.loading import load_text
from flexrr.recon.reconfigure import reconfigure, room_objective
from flexrr.recon.result import Answer
from flexrr.simulate.predict import Status, predict, predicted_trace, rss_of_changes
from flexrr.task import expr as x
from flexrr.task.plan import Plan, bind_plan
from flexrr.task.task import State, Task

#: The witness' margin on every noised goal, in standard deviations of what the noise adds to the fluent.
SLACK_SIGMAS = 4.0
#: Where each bound is drawn between the witness' edge (0) and the plan's value (1).
STRICTNESS = (0.1, 0.9)
#: ReCon's budget for a witness at step 0 (when the generator has none).
WITNESS_BUDGET_S = 10.0

UPPER = ("<", "<=")
LOWER = (">", ">=")


@dataclass(frozen=True, slots=True)
class Slackened:
    """A case with its re-drawn bounds: the new case and the bound of each goal that was re-drawn."""

    generated: Generated
    bounds: dict[int, float]


def with_slack(
    generated: Generated, noised: Collection[str], level: float, sigmas: float = SLACK_SIGMAS
) -> Slackened | None:
    """The case with its noised goals re-drawn around a witness (see the module's docstring), or ``None``.

    ``noised`` names the fluents (their function names, as in the noise
    specification) whose changes the run-time noise perturbs, ``level`` its
    relative standard deviation.
    """
    task, plan = _load(generated)
    if predict(task, plan).status is not Status.PARTIALLY_VALID:
        return None
    goals = [(i, c) for i, g in enumerate(task.problem.goal) if (c := _bounded(g, noised)) is not None]
    if not goals:
        return None
    plan_trace = predicted_trace(task, plan)
    witness = _witness(task, plan, plan_trace, noised)
    if witness is None:
        return None
    witness_trace = predicted_trace(task, witness)
    rng = rng_for(generated.domain, generated.size, generated.seed, f"slack/{generated.hard}")
    new: dict[int, float] = {}
    for i, g in goals:
        name = _name(g)
        w, p = task.value(witness_trace[-1], name), task.value(plan_trace[-1], name)
        if w is None or p is None:
            return None
        room = sigmas * level * _spread(task, witness_trace, name)
        v = rng.uniform(*STRICTNESS)
        if g.op in UPPER:
            edge = w + room
            new[i] = math.ceil((edge + v * max(0.0, p - edge)) * 100) / 100
        else:
            edge = w - room
            new[i] = math.floor((edge - v * max(0.0, edge - p)) * 100) / 100
    out = apply_bounds(replace(generated, witness_text=_plan_text(witness)), new)
    task2, plan2 = _load(out)
    if predict(task2, plan2).status is not Status.PARTIALLY_VALID:
        return None
    if not predict(task2, _rebind(task2, witness)).valid:
        return None
    return Slackened(out, new)


def apply_bounds(generated: Generated, bounds: Mapping[int, float]) -> Generated:
    """The case with the right-hand side of goal ``i`` set to ``bounds[i]`` (the problem rewritten)."""
    if not bounds:
        return generated
    from flexrr import domains
    from flexrr.lang.load import load_domain, problem_from_text

    domain = load_domain(domains.resolve_domain(generated.domain))
    problem = problem_from_text(generated.problem_text, domain, f"{generated.name}.pddl")
    goal = list(problem.goal)
    for index, value in bounds.items():
        condition = goal[int(index)]
        if not isinstance(condition, m.Comparison):
            raise ValueError(f"{generated.name}: goal {index} is not a comparison")
        goal[int(index)] = replace(condition, rhs=m.Number(float(value)))
    changed = ", ".join(f"goal {i} -> {v:g}" for i, v in sorted(bounds.items()))
    text = f"; {generated.name} with §7.2 slack ({changed})\n" + write_problem(
        replace(problem, goal=tuple(goal))
    )
    return replace(generated, problem_text=text)


def _load(generated: Generated) -> tuple[Task, Plan]:
    loaded = load_text(generated.domain, generated.problem_text, generated.plan_text, generated.name)
    assert loaded.plan is not None
    return loaded.task, loaded.plan


def _bounded(goal: m.Condition, noised: Collection[str]) -> m.Comparison | None:
    """A goal ``(op fluent number)`` (op one of < <= > >=) on a noised fluent, else ``None``."""
    if not isinstance(goal, m.Comparison) or goal.op not in UPPER + LOWER:
        return None
    if not isinstance(goal.lhs, m.FluentTerm) or not isinstance(goal.rhs, m.Number):
        return None
    return goal if goal.lhs.function in noised else None


def _name(goal: m.Condition) -> str:
    assert isinstance(goal, m.Comparison) and isinstance(goal.lhs, m.FluentTerm)
    return fluent_text(goal.lhs)


def _spread(task: Task, trace: Sequence[State], name: str) -> float:
    """sqrt(Σ δ²) over the plan's changes δ of fluent ``name``: what noise of level 1 adds, in one σ."""
    return rss_of_changes([task.value(s, name) for s in trace])


def _witness(task: Task, plan: Plan, trace: Sequence[State], noised: Collection[str]) -> Plan | None:
    """The reconfiguration at step 0 that leaves the noised goals the most room, in σ of the noise (by MILP).

    σ of a goal is taken along ``trace``, the plan's predicted states.
    """

    def sigma(condition: x.NumCondition) -> float | None:
        e = condition.expr
        if not isinstance(e, x.Linear) or len(e.terms) != 1:
            return None
        name = task.fluents[e.terms[0][0]]
        return _spread(task, trace, name) if name[1:-1].split()[0] in noised else None

    expression = room_objective(task, sigma)
    if expression is None:
        return None
    result = reconfigure(
        task,
        plan,
        0,
        task.init,
        backend="milp",
        timeout_s=WITNESS_BUDGET_S,
        minimal_change=False,
        objective=("minimize", expression, "slack"),
    )
    if result.status is Answer.RECONFIGURED and result.plan is not None:
        return result.plan
    return None


def _plan_text(plan: Plan) -> str:
    return "".join(step.text() + "\n" for step in plan)


def _rebind(task: Task, plan: Plan) -> Plan:
    return bind_plan(task, parse_plan_text(_plan_text(plan), "<witness>"))
