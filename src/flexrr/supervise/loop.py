"""FLEX-RR's supervision loop (Alg. 2-5): sense, predict, then execute, reconfigure or replan.

The conservative rule of the thesis holds throughout: a step is executed only
when the whole remaining plan is predicted valid from the observed state. A
partially valid plan is handed to ReCon (Alg. 4); when ReCon finds nothing,
or the plan is invalid, the planner replans from the observed state (Alg. 5).
FLEX-R never replans, FLEX-REPLAN never reconfigures. A repaired plan keeps
the executed prefix, so stability is measured on whole plans: against the
plan before the repair and against the original plan.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from flexrr.clock import cpu as _cpu
from flexrr.errors import UsageError
from flexrr.plan.planner import PlanStatus
from flexrr.plan.registry import make_planner
from flexrr.recon.backends import DEFAULT_BACKEND
from flexrr.recon.backends.solvers import preload_for
from flexrr.recon.dmap import Dmap
from flexrr.recon.reconfigure import reconfigure, reserve_level
from flexrr.recon.result import Answer, ReconResult
from flexrr.simulate.apply import goal_violation
from flexrr.simulate.predict import Prediction, Status, predict, predicted_trace
from flexrr.supervise import bounds
from flexrr.supervise.deviation import Deviation
from flexrr.supervise.environment import Environment, ExecutionError, bind_observation, rebind_action
from flexrr.supervise.log import EventLog
from flexrr.supervise.records import (
    Outcome,
    ReconDetails,
    Repair,
    RepairAnswer,
    RepairDetails,
    RepairKind,
    ReplanDetails,
    ReserveDetails,
    StepRecord,
    StepStatus,
)
from flexrr.supervise.records import RunSummary as RunSummary  # the run's result, where it always was
from flexrr.supervise.stability import Costs, items, stability
from flexrr.task.plan import Plan, Step, plan_text
from flexrr.task.stateio import state_to_json
from flexrr.task.task import State, Task

if TYPE_CHECKING:
    from flexrr.kernel.support import SupervisorSupport

MODES = ("flex-rr", "flex-r", "flex-replan")


#: The share of ReCon's budget a proactive reconfiguration (a valid plan short of its reserve) may use.
PROACTIVE_SHARE = 0.1
#: The default reserve, in standard deviations of the model error observed so far (``supervise.deviation``).
RESERVE = 3.0


@dataclass(frozen=True, slots=True)
class Config:
    """How to supervise. Budgets default to the thesis' (§7.1): ReCon 30 s, Replan 170 s (200 s for FLEX-REPLAN).

    ``minimal_change`` asks ReCon for the fewest changed modalities (the
    thesis took the first reconfiguration Choco found); ``most_slack``
    breaks their tie toward the one that leaves the numeric goals the most
    room (``recon.reconfigure.slack_objective``), so the same stability and
    more of the noise absorbed before the next impasse. ``reserve``: at an
    impasse ReCon first looks for a reconfiguration that leaves every
    numeric goal ``reserve`` standard deviations of what the model's error,
    as observed so far (``supervise.deviation``), may add up to over the
    steps left (``recon.reconfigure.reserve_task``), and only if there is
    none for one that just meets the goals; and
    before each step of a valid plan whose room on some goal has fallen
    below the reserve, a reconfiguration that restores it is adopted if one
    exists (a *proactive* reconfiguration; the plan runs on as it is
    otherwise). 0 turns both off: the thesis' purely reactive FLEX-RR.
    """

    mode: str = "flex-rr"
    recon_budget_s: float = 30.0
    replan_budget_s: float | None = None
    backend: str = DEFAULT_BACKEND
    planner: str = "builtin"
    planner_cmd: str | None = None
    minimal_change: bool = True
    most_slack: bool = True
    reserve: float = RESERVE
    kernel_monitoring: bool = False
    kernel_replanning: bool = False
    max_repairs: int = 100
    costs: Costs = field(default_factory=Costs)
    #: Run every controllable (durative) step under ActS in a durative environment (Ch. 9, Alg. 10).
    acts: bool = False
    #: ActS's tie-breaking among equally safe modalities: thesis, most-room or closest (§9.4.2).
    acts_heuristic: str = "thesis"
    #: With ``acts``: False keeps only the invariant check (the thesis' basic architecture, "ActS off").
    acts_control: bool = True

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise UsageError(f"unknown configuration '{self.mode}' (known: {', '.join(MODES)})")

    @property
    def replan_budget(self) -> float:
        if self.replan_budget_s is not None:
            return self.replan_budget_s
        return 200.0 if self.mode == "flex-replan" else 170.0

    @property
    def reconfigures(self) -> bool:
        return self.mode in ("flex-rr", "flex-r")

    @property
    def replans(self) -> bool:
        return self.mode in ("flex-rr", "flex-replan")

    def as_json(self) -> dict[str, object]:
        return {
            "mode": self.mode,
            "recon_budget_s": self.recon_budget_s,
            "replan_budget_s": self.replan_budget,
            "backend": self.backend,
            "planner": self.planner,
            "minimal_change": self.minimal_change,
            "most_slack": self.most_slack,
            "reserve": self.reserve,
            "kernel_monitoring": self.kernel_monitoring,
            "kernel_replanning": self.kernel_replanning,
            "acts": self.acts,
        }


def dynamic_json(task: Task, state: State) -> dict[str, object]:
    """The dynamic part of a state (static facts are logged once, at the start)."""
    full = state_to_json(task, state)
    return {
        "atoms": [a for a in full["atoms"] if a not in task.static_atoms],
        "fluents": {k: v for k, v in full["fluents"].items() if k not in task.static_values},
    }


def rebind_plan(task: Task, plan: Plan) -> Plan:
    steps = []
    for s in plan:
        action = rebind_action(task, s.action)
        modality = action.modality(s.modality.name)
        assert modality is not None
        steps.append(Step(action, modality))
    return tuple(steps)


class Supervisor:
    """Runs one plan in one environment (Alg. 2); :meth:`run` returns the summary."""

    def __init__(
        self, task: Task, plan: Plan, env: Environment, config: Config = Config(), log: EventLog | None = None
    ) -> None:
        self.task = task
        self.plan = plan
        self.original = plan
        self.env = env
        self.config = config
        self.log = log or EventLog()
        self.dmap: Dmap | None = None
        self.counts = dict.fromkeys(RepairKind, 0)
        self.repair_cpu = 0.0
        self.repair_wall = 0.0
        self.repairs: list[Repair] = []
        self.deviation = Deviation(task)
        self.pending: tuple[State, State] | None = None  # (state before the last step, its prediction after)
        self.kernels: SupervisorSupport | None = None
        self.tracked = bounds.tracked_fluents(task)
        if config.kernel_monitoring or config.kernel_replanning:
            self.kernels = _kernel_support()
        if config.reconfigures:  # under a tight budget, the solvers' import is start-up, not a repair's
            preload_for(config.backend, config.recon_budget_s * PROACTIVE_SHARE)

    # ------------------------------------------------------------ prediction
    def predict(self, state: State, i: int, trace: bool = False) -> Prediction:
        """The plan's status from step ``i`` (by the kernels with kernel monitoring); ``trace``: with its states."""
        if self.config.kernel_monitoring and self.kernels is not None:
            return self.kernels.monitor(self.task, self.plan, state, i)
        return predict(self.task, self.plan, state, i, trace=trace)

    # ------------------------------------------------------------ repairs
    def _record(
        self,
        kind: RepairKind,
        answer: RepairAnswer,
        new_plan: Plan | None,
        wall: float,
        cpu: float,
        details: RepairDetails | None = None,
    ) -> Repair:
        self.repair_cpu += cpu
        self.repair_wall += wall
        record = Repair(kind, answer, wall, cpu, details)
        if new_plan is not None:
            self.counts[kind] += 1
            record = replace(
                record,
                plan=plan_text(new_plan),
                stability_previous=stability(items(self.plan), items(new_plan), self.config.costs),
                stability_original=stability(items(self.original), items(new_plan), self.config.costs),
            )
        self.repairs.append(record)
        return record

    def amend(self, record: Repair, new: Repair) -> Repair:
        """``new`` (``record`` completed) in place of ``record`` among the run's repairs."""
        self.repairs = [new if r is record else r for r in self.repairs]
        return new

    def base(self, i: int) -> Plan:
        """The plan ReCon changes as little as it can: the original while the rest has its actions, else the plan.

        Counting changes against the original's modalities (not the last
        repair's) lets a repair undo an earlier change rather than add one,
        and final stability is measured against the original.
        """
        rest, original = self.plan[i:], self.original[i:]
        if len(rest) == len(original) and all(
            a.action.name == b.action.name for a, b in zip(rest, original, strict=True)
        ):
            return self.original
        return self.plan

    def adopted(self, result: ReconResult, base: Plan, i: int) -> Plan | None:
        """The executed steps as they were, then the rest as ReCon answered it (``None``: no new plan).

        The original's own modalities count as an answer when ReCon finds
        them valid again from here (``ALREADY_VALID`` on a base that is not
        the current plan).
        """
        if result.plan is None or not (
            result.status is Answer.RECONFIGURED
            or (result.status is Answer.ALREADY_VALID and base is not self.plan)
        ):
            return None
        return self.plan[:i] + result.plan[i:]

    def recon(
        self,
        state: State,
        i: int,
        factors: list[float],
        budget_s: float,
        prediction: Prediction | None = None,
    ) -> tuple[ReconResult, Plan | None]:
        """ReCon from step ``i`` on :meth:`base` with the reserve ``factors``: its answer and the plan to adopt.

        The plan's :class:`Dmap` is built once per plan version; ``prediction``
        (the current plan's from ``i``, with its trace) is handed on when ReCon
        works on the current plan.
        """
        base = self.base(i)
        if self.dmap is None or self.dmap.plan is not base:
            self.dmap = Dmap(self.task, base)
        result = reconfigure(
            self.task,
            base,
            i,
            state,
            backend=self.config.backend,
            timeout_s=budget_s,
            minimal_change=self.config.minimal_change,
            dmap=self.dmap,
            most_slack=self.config.most_slack,
            reserve=factors,
            prediction=prediction if base is self.plan else None,
        )
        return result, self.adopted(result, base, i)

    def reconfigure(self, state: State, i: int) -> tuple[Plan | None, Repair]:
        wall0, cpu0 = time.perf_counter(), _cpu()
        result, new = self.recon(
            state, i, self.deviation.factors(self.config.reserve), self.config.recon_budget_s
        )
        wall, cpu = time.perf_counter() - wall0, _cpu() - cpu0
        details = ReconDetails(
            result.changed,
            result.optimal,
            tuple(result.conflict),
            result.stats.get("numeric_variables"),
            result.stats.get("constraints"),
        )
        answer = RepairAnswer.RECONFIGURED if new is not None else RepairAnswer.of_recon(result.status)
        return new, self._record(RepairKind.RECONFIGURE, answer, new, wall, cpu, details)

    def keep_reserve(self, state: State, i: int, trace: tuple[State, ...]) -> Repair | None:
        """Before a step of a valid plan: if a goal's room fell below the reserve, reconfigure to restore it.

        ``trace`` is the plan's predicted states from ``i`` on. A
        reconfiguration is adopted only if it keeps a larger share of the
        reserve (``recon.reconfigure.RESERVE_LEVELS``) than the plan does.
        Returns the attempt's record (``proactive``; the plan runs on as it
        is when nothing keeps more), or ``None`` when the reserve holds.
        """
        factors = self.deviation.factors(self.config.reserve)
        # the loop found the plan valid from ``i``; without kernel monitoring, ``trace`` is the predictor's
        prediction: Prediction | None = None
        if not self.config.kernel_monitoring:
            prediction = Prediction(Status.VALID, None, trace[-1], trace, i)
        kept = reserve_level(self.task, self.plan, state, i, trace, factors, prediction)
        if kept is None:
            return None
        wall0, cpu0 = time.perf_counter(), _cpu()
        # optional work before a step that would run anyway: a tenth of ReCon's budget
        budget = self.config.recon_budget_s * PROACTIVE_SHARE
        result, new = self.recon(state, i, factors, budget, prediction)
        if new is not None:
            level = reserve_level(self.task, new, state, i, None, factors, result.prediction)
            if level is not None and level <= kept:
                new = None
        wall, cpu = time.perf_counter() - wall0, _cpu() - cpu0
        details = ReserveDetails(result.changed, result.optimal, result.detail)
        answer = RepairAnswer.RECONFIGURED if new is not None else RepairAnswer.RESERVE_SHORT
        record = self._record(RepairKind.RECONFIGURE, answer, new, wall, cpu, details)
        if new is not None:
            self.plan = new
        return record

    def replan(self, state: State, i: int) -> tuple[Plan | None, Repair]:
        wall0, cpu0 = time.perf_counter(), _cpu()
        if self.config.kernel_replanning and self.kernels is not None:
            patched = self.kernels.replan(self.task, self.plan, state, i, self.config)
            if patched is not None:
                wall, cpu = time.perf_counter() - wall0, _cpu() - cpu0
                return patched, self._record(
                    RepairKind.KERNEL_REPLAN, RepairAnswer.SOLVED, patched, wall, cpu
                )
        planner = make_planner(self.config.planner, command=self.config.planner_cmd)
        result = planner.solve(self.task, state, self.task.goal, self.config.replan_budget)
        wall, cpu = time.perf_counter() - wall0, _cpu() - cpu0
        new: Plan | None = None
        if result.status is PlanStatus.SOLVED:
            candidate = self.plan[:i] + result.plan
            if predict(self.task, candidate, state, i).status is Status.VALID:
                new = candidate
        answer = (
            RepairAnswer.of_plan(result.status)
            if new is not None or result.status is not PlanStatus.SOLVED
            else RepairAnswer.INVALID_PLAN
        )
        details = ReplanDetails(result.planner, result.expanded, len(result.plan))
        return new, self._record(RepairKind.REPLAN, answer, new, wall, cpu, details)

    # ------------------------------------------------------------ the loop
    def describe(
        self, event: StepRecord, prediction: Prediction, state: State, i: int, reserve: bool
    ) -> StepRecord:
        """A step's record with what its report needs: predicted values, the failing values, the reserve.

        The predicted values of the tracked fluents to the plan's end are
        logged at the first step and at every impasse; the reserve's room
        whenever the reserve is on.
        """
        impasse = prediction.status is not Status.VALID
        if not (impasse or i == 0 or reserve):
            return event
        trace = prediction.trace
        if trace is None or self.config.kernel_monitoring:
            trace = predicted_trace(self.task, self.plan, state, i)
        if impasse or i == 0:
            event = replace(event, predicted=bounds.predicted_json(self.task, trace, self.tracked))
        if prediction.failure is not None and event.failure is not None:
            values = bounds.failure_values(self.task, self.plan, trace, i, prediction.failure)
            if values is not None:
                event = replace(event, failure={**event.failure, "values": values})
        if reserve:
            room = bounds.reserve_room(self.task, trace, self.deviation.factors(self.config.reserve))
            event = replace(event, reserve_room=tuple(room))
        return event

    def start_event(self) -> dict[str, object]:
        """The ``start`` line of the log: the configuration, the task, the original plan, the static facts."""
        return {
            "event": "start",
            "config": self.config.as_json(),
            "domain": self.task.domain.name,
            "problem": self.task.problem.name,
            "goal": bounds.goal_json(self.task),
            "tracked": [self.task.fluents[f] for f in self.tracked],
            "plan": plan_text(self.plan),
            "static": {
                "atoms": sorted(self.task.static_atoms),
                "fluents": dict(sorted(self.task.static_values.items())),
            },
        }

    def sense(self) -> State:
        """Observe the world; when a static fact changed, the model (task, plans, caches) follows it."""
        task, state = bind_observation(self.task, self.env.observe())
        if task is not self.task:
            self.task = task
            self.plan = rebind_plan(task, self.plan)
            self.original = rebind_plan(task, self.original)
            self.dmap = None
            self.deviation = Deviation(task)
            self.pending = None
            self.tracked = bounds.tracked_fluents(task)
        if self.pending is not None:
            self.deviation.observe(*self.pending, state)
            self.pending = None
        return state

    def run(self) -> RunSummary:
        self.log.write(self.start_event())
        i, state, end = 0, self.task.init, None
        while end is None:
            state = self.sense()
            end, i = self.step(state, i)
        return self.finish(state, i, end)

    def step(self, state: State, i: int) -> tuple[_End | None, int]:
        """One supervision step from the observed ``state``: how the run ends (``None``: it goes on) and the next step."""
        observed = dynamic_json(self.task, state)
        if goal_violation(self.task, state) is None:
            self.log.write(StepRecord(i, observed, StepStatus.GOAL))
            n = len(self.plan)
            early = f"goal reached early, after {i} of {n} steps"
            return _End(Outcome.SUCCESS, "goal reached" if i == n else early), i
        keeps_reserve = self.config.reconfigures and self.config.reserve > 0
        prediction = self.predict(state, i, trace=keeps_reserve)
        failure = prediction.failure.as_json() if prediction.failure else None
        event = StepRecord(i, observed, StepStatus.of(prediction.status), failure)
        event = self.describe(event, prediction, state, i, keeps_reserve)
        if prediction.status is Status.VALID:
            return self.execute(event, prediction, state, i, keeps_reserve)
        return self.repair(event, prediction, state, i), i

    def execute(
        self, event: StepRecord, prediction: Prediction, state: State, i: int, keeps_reserve: bool
    ) -> tuple[_End | None, int]:
        """Run step ``i`` of a valid plan (after keeping its reserve, when on)."""
        if i >= len(self.plan):  # cannot happen: a valid empty rest means the goal holds
            self.log.write(event)
            return _End(Outcome.FAILURE, "plan finished without reaching the goal"), i
        after: State | None = None
        if keeps_reserve:
            trace = prediction.trace or predicted_trace(self.task, self.plan, state, i)
            attempt = self.keep_reserve(state, i, trace)
            if attempt is not None:
                if attempt.answer is RepairAnswer.RECONFIGURED:  # the plan changed: its new prediction
                    trace = predicted_trace(self.task, self.plan, state, i)
                    predicted = bounds.predicted_json(self.task, trace, self.tracked)
                    attempt = self.amend(attempt, replace(attempt, predicted=predicted))
                event = replace(event, reserve=attempt)
            after = trace[1]
        step = self.plan[i]
        pre = tuple(bounds.condition_json(self.task, c) for c in step.modality.preconditions)
        event = replace(event, preconditions=pre)
        try:
            if self.config.acts and _durative(self.env, step):
                from flexrr.acts.supervision import supervise_step

                durative = supervise_step(self, state, i, step)
                event = replace(event, acts=durative.outcome)
                if not durative.completed:  # an abort is a failure that goes to replanning (§9.4)
                    self.log.write(replace(event, execute=step.text()))
                    return None, i
            else:
                self.env.execute(step)
        except ExecutionError as exc:
            self.log.write(replace(event, error=str(exc)))
            return _End(Outcome.FAILURE, f"environment error: {exc}"), i
        self.log.write(replace(event, execute=step.text()))
        if after is not None:
            self.pending = (state, after)
        return None, i + 1

    def repair(self, event: StepRecord, prediction: Prediction, state: State, i: int) -> _End | None:
        """At an impasse: reconfigure (a partially valid plan), else replan; ``None`` when a repair was adopted."""
        cfg = self.config
        if sum(not r.proactive for r in self.repairs) >= cfg.max_repairs:
            self.log.write(event)
            return _End(Outcome.FAILURE, f"more than {cfg.max_repairs} repairs")
        new: Plan | None = None
        repairs: list[Repair] = []
        if prediction.status is Status.PARTIALLY_VALID and cfg.reconfigures:
            new, record = self.reconfigure(state, i)
            repairs.append(record)
        if new is None and cfg.replans:
            new, record = self.replan(state, i)
            repairs.append(record)
        if new is not None:
            trace = predicted_trace(self.task, new, state, i)
            predicted = bounds.predicted_json(self.task, trace, self.tracked)
            repairs[-1] = self.amend(repairs[-1], replace(repairs[-1], predicted=predicted))
        self.log.write(replace(event, repairs=tuple(repairs)))
        if new is None:
            if prediction.status is Status.INVALID and not cfg.replans:
                return _End(Outcome.FAILURE, "the plan is invalid and this configuration does not replan")
            return _End(Outcome.FAILURE, _no_repair_reason(repairs))
        self.plan = new
        return None

    def finish(self, state: State, i: int, end: _End) -> RunSummary:
        """The run's summary (written as the log's last line)."""
        success = end.outcome is Outcome.SUCCESS
        final_stability = (
            stability(items(self.original), items(self.plan[:i]), self.config.costs) if success else 0.0
        )
        summary = RunSummary(
            outcome=end.outcome,
            reason=end.reason,
            steps=i,
            reconfigurations=self.counts[RepairKind.RECONFIGURE],
            replans=self.counts[RepairKind.REPLAN],
            kernel_replans=self.counts[RepairKind.KERNEL_REPLAN],
            repair_cpu_s=self.repair_cpu,
            repair_wall_s=self.repair_wall,
            stability=final_stability,
            final_state=state_to_json(self.task, state),
            executed=tuple(s.text() for s in self.plan[:i]),
            repairs=tuple(self.repairs),
        )
        self.log.write(summary.event_json())
        return summary


@dataclass(frozen=True, slots=True)
class _End:
    """How a run ended: its outcome and why."""

    outcome: Outcome
    reason: str


def _no_repair_reason(repairs: list[Repair]) -> str:
    """Why no repair came back, from the last attempt's answer: proven impossible, or out of budget."""
    if not repairs:
        return "no repair (none: None)"
    last = repairs[-1]
    answer = last.answer
    if last.kind is RepairKind.RECONFIGURE:
        if answer is RepairAnswer.INFEASIBLE:
            return "ReCon proved that no reconfiguration exists"
        if answer is RepairAnswer.TIMEOUT:
            return "ReCon found no reconfiguration within the budget"
        return f"ReCon found no reconfiguration ({answer.value})"
    if answer is RepairAnswer.UNSOLVABLE:
        return "the replanner proved the goal unreachable from the observed state"
    if answer is RepairAnswer.TIMEOUT:
        return "no repair within the budget"
    return f"no repair ({last.kind.value}: {answer.value})"


def _durative(env: Environment, step: Step) -> bool:
    """A step ActS supervises: an action with an over-all condition, in an environment that can start it."""
    a = step.action
    return hasattr(env, "start") and bool(a.over_all_num or a.over_all_pos or a.over_all_neg)


def _kernel_support() -> SupervisorSupport:
    from flexrr.kernel.support import SupervisorSupport  # only runs that monitor kernels import it

    return SupervisorSupport()


def supervise(
    task: Task, plan: Plan, env: Environment, config: Config = Config(), log: EventLog | None = None
) -> RunSummary:
    """Run ``plan`` in ``env`` under FLEX-RR (or FLEX-R / FLEX-REPLAN, per ``config.mode``)."""
    return Supervisor(task, plan, env, config, log).run()
