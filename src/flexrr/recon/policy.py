"""ReCon's policy (§6.5 and beyond): what to ask the solving stage, and in which order.

* **Reserve levels.** With a reserve, ReCon asks first for a reconfiguration
  that keeps the full reserve on every numeric goal (:func:`reserve_task`),
  then half and a quarter of it (:data:`RESERVE_LEVELS`), before one that just
  meets the goals. Every level is solved on the same :class:`~flexrr.recon.dmap.Dmap`
  (the tightened goals are handed to :meth:`~flexrr.recon.dmap.Dmap.at`).
* **Most slack.** Among the fewest-change reconfigurations, the one that
  leaves the goals the most room (:func:`slack_objective`), with the
  request's backend if it can bound the number of changes, else the MILP.

The caller gives the plan's model and prediction (:class:`Case`); the policy
never classifies the plan and never calls itself.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from flexrr.clock import Stopwatch
from flexrr.deadline import Deadline, OutOfTime
from flexrr.recon.backends import Backend, backend
from flexrr.recon.dmap import Dmap, DmapInstance
from flexrr.recon.result import Answer, Objective, ReconResult, Request
from flexrr.recon.solve import Problem, Solved, apply_assignment, changes, meets, solve, solve_instance
from flexrr.simulate.predict import Prediction, predict, rss_of_changes
from flexrr.task import expr as x
from flexrr.task.plan import Plan
from flexrr.task.task import State, Task

#: The reserve is tried in full, then at half and a quarter of it, before none.
RESERVE_LEVELS = (1.0, 0.5, 0.25)
#: The backend of the most-slack tie-break when the request's cannot bound the number of changes.
SLACK_BACKEND = "milp"


@dataclass(frozen=True, slots=True)
class Policy:
    """What the caller asks of ReCon; ``objective`` is over the task's fluents, ``factors`` one per numeric goal."""

    backend: Backend
    minimal_change: bool = True
    objective: Objective | None = None
    most_slack: bool = False
    factors: tuple[float, ...] = ()

    @property
    def spares(self) -> bool:
        return any(f > 0 for f in self.factors)


class Case:
    """The plan to reconfigure from ``step`` in ``state``: its prediction, and its model built at most once."""

    def __init__(
        self, task: Task, plan: Plan, step: int, state: State, prediction: Prediction, dmap: Dmap | None
    ) -> None:
        self.task, self.plan, self.step, self.state = task, plan, step, state
        self.prediction = prediction
        self._dmap = dmap

    @property
    def dmap(self) -> Dmap:
        if self._dmap is None:
            self._dmap = Dmap(self.task, self.plan)
        return self._dmap

    def problem(self, goals: Task) -> Problem:
        """The DMAP of the plan from here, for the numeric goals of ``goals``."""
        tight = None if goals is self.task else goals.goal.numeric
        return Problem(self.task, goals, self.plan, self.state, self.dmap.at(self.step, self.state, tight))


def objective_over(instance: DmapInstance, objective: Objective) -> Objective:
    """Restate an objective over the task's fluents as one over the instance's final-layer variables.

    A fluent that is not a variable of the instance (the remaining modalities
    cannot change its final value) is replaced by that value.
    """
    fluent_to_var = {f: k for k, f in enumerate(instance.variable_ids)}
    expr = x.project(objective.expr, fluent_to_var, instance.fixed_final)
    return Objective(objective.direction, expr, objective.text)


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


def reserve_level(
    task: Task,
    plan: Plan,
    state: State,
    step: int,
    trace: Sequence[State] | None,
    factors: Sequence[float],
    prediction: Prediction | None = None,
) -> float | None:
    """The largest of :data:`RESERVE_LEVELS` of the reserve ``factors`` that ``plan`` keeps from ``step``.

    ``None`` when it keeps the full reserve (or there is none to keep), 0.0
    when it keeps less than the smallest level. ``trace``: the plan's
    predicted states from ``step``; ``prediction``: its prediction from
    ``step`` (each made when not given; one prediction decides every level).
    """
    if prediction is None or (trace is None and prediction.trace is None):
        prediction = predict(task, plan, state, step, trace=trace is None)
    if trace is None:
        trace = prediction.trace
    assert trace is not None
    for level in RESERVE_LEVELS:
        tight = reserve_task(task, trace, [f * level for f in factors])
        if tight is None or meets(tight, prediction):
            return None if level == RESERVE_LEVELS[0] else level
    return 0.0


def with_reserve(case: Case, policy: Policy, deadline: Deadline) -> ReconResult | None:
    """The reconfiguration with the largest reserve level the plan does not already keep, or ``None``.

    Each level of :data:`RESERVE_LEVELS` above what the plan keeps
    (:func:`reserve_level`), largest first: the plan is solved for the goals
    tightened by it, and the simulator checks the answer against them.
    """
    trace = case.prediction.trace
    assert trace is not None
    kept = reserve_level(case.task, case.plan, case.state, case.step, trace, policy.factors, case.prediction)
    if kept is None:
        return None
    for level in (level for level in RESERVE_LEVELS if level > kept):
        tight = reserve_task(case.task, trace, [f * level for f in policy.factors])
        assert tight is not None  # the plan keeps less than this level, so there is a reserve
        if deadline.expired():
            return None
        try:
            spared = fewest(case, tight, policy, deadline)
        except OutOfTime:
            continue
        if spared.status is Answer.RECONFIGURED and spared.plan is not None:
            detail = f"with {level:g} of the reserve; {spared.detail}".rstrip("; ")
            return replace(spared, detail=detail)
    return None


def fewest(
    case: Case, goals: Task, policy: Policy, deadline: Deadline, clock: Stopwatch | None = None
) -> ReconResult:
    """The reconfiguration the policy asks for, for the numeric goals of ``goals``, with the tie-break.

    ``clock``: since when the reconfiguration's time is counted (from now when ``None``).
    """
    clock = clock or Stopwatch()
    deadline.check()
    problem = case.problem(goals)
    # the budget covers the whole call: what the prediction and the model's update took is spent
    deadline.check()
    request = Request(deadline=deadline, minimal_change=policy.minimal_change)
    if policy.objective is not None:
        request = replace(request, objective=objective_over(problem.instance, policy.objective))
    solved = solve(problem, request, policy.backend, clock)
    result = solved.result
    if (
        result.status is Answer.RECONFIGURED
        and policy.most_slack
        and policy.minimal_change
        and policy.objective is None
        and solved.answer.optimal
    ):
        return most_slack(problem, solved, policy.backend, deadline) or result
    return result


def slack_backend(chosen: Backend) -> Backend:
    """The request's backend when it bounds the number of changes, else :data:`SLACK_BACKEND`."""
    return chosen if getattr(chosen, "bounds_changes", False) else backend(SLACK_BACKEND)


def most_slack(problem: Problem, solved: Solved, chosen: Backend, deadline: Deadline) -> ReconResult | None:
    """The reconfiguration with at most as many changes that leaves the goals the most room, if found in time."""
    result, answer = solved.result, solved.answer
    assert result.plan is not None and result.prediction is not None
    expression = slack_objective(problem.goals, result.prediction.final_state, problem.state)
    if expression is None or deadline.expired() or answer.assignment is None:
        return None
    instance = problem.instance
    request = Request(
        deadline=deadline,
        minimal_change=False,
        objective=objective_over(instance, Objective("minimize", expression, "slack")),
        start=answer.assignment,
        max_changes=result.changed,
    )
    tie_break = slack_backend(chosen)
    roomier, used = solve_instance(instance, request, tie_break)
    if roomier.status is not Answer.RECONFIGURED or roomier.assignment is None:
        return None
    new_plan = apply_assignment(problem.plan, instance, roomier.assignment)
    prediction, ok = problem.check(new_plan)
    if not ok:
        return None
    return replace(
        result,
        plan=new_plan,
        backend=f"{result.backend}+{used}",
        changed=changes(problem.plan, new_plan, problem.step),
        prediction=prediction,
    )
