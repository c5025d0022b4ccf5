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
from dataclasses import dataclass, field
from typing import Any

from flexrr.clock import cpu as _cpu
from flexrr.errors import FlexrrError, UsageError
from flexrr.plan.planner import PlanStatus
from flexrr.plan.registry import make_planner
from flexrr.recon.backends import DEFAULT_BACKEND
from flexrr.recon.dmap import Dmap
from flexrr.recon.reconfigure import reconfigure, reserve_level
from flexrr.recon.result import Answer, ReconResult
from flexrr.simulate.apply import goal_violation
from flexrr.simulate.predict import Prediction, Status, predict, predicted_trace
from flexrr.supervise import bounds
from flexrr.supervise.deviation import Deviation
from flexrr.supervise.environment import Environment, ExecutionError, bind_observation, rebind_action
from flexrr.supervise.log import EventLog
from flexrr.supervise.stability import Costs, items, stability
from flexrr.task.plan import Plan, Step, plan_text
from flexrr.task.stateio import state_to_json
from flexrr.task.task import State, Task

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

    def as_json(self) -> dict[str, Any]:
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


@dataclass(frozen=True, slots=True)
class RunSummary:
    outcome: str  # "success" | "failure"
    reason: str
    steps: int
    reconfigurations: int
    replans: int
    kernel_replans: int
    repair_cpu_s: float
    repair_wall_s: float
    stability: float
    final_state: dict[str, Any]
    executed: tuple[str, ...]
    repairs: tuple[dict[str, Any], ...] = ()

    def as_json(self) -> dict[str, Any]:
        return {
            "outcome": self.outcome,
            "reason": self.reason,
            "steps": self.steps,
            "reconfigurations": self.reconfigurations,
            "replans": self.replans,
            "kernel_replans": self.kernel_replans,
            "repair_cpu_s": self.repair_cpu_s,
            "repair_wall_s": self.repair_wall_s,
            "stability": self.stability,
            "final_state": self.final_state,
        }


def dynamic_json(task: Task, state: State) -> dict[str, Any]:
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
        self.counts = {"reconfigure": 0, "replan": 0, "kernel-replan": 0}
        self.repair_cpu = 0.0
        self.repair_wall = 0.0
        self.repairs: list[dict[str, Any]] = []
        self.deviation = Deviation(task)
        self.pending: tuple[State, State] | None = None  # (state before the last step, its prediction after)
        self.kernels: Any = None
        self.tracked = bounds.tracked_fluents(task)
        if config.kernel_monitoring or config.kernel_replanning:
            self.kernels = _kernel_support()

    # ------------------------------------------------------------ prediction
    def predict(self, state: State, i: int, trace: bool = False) -> Prediction:
        """The plan's status from step ``i`` (by the kernels with kernel monitoring); ``trace``: with its states."""
        if self.config.kernel_monitoring and self.kernels is not None:
            return self.kernels.monitor(self.task, self.plan, state, i)  # type: ignore[no-any-return]
        return predict(self.task, self.plan, state, i, trace=trace)

    # ------------------------------------------------------------ repairs
    def _record(
        self, kind: str, answer: str, new_plan: Plan | None, wall: float, cpu: float, extra: dict[str, Any]
    ) -> dict[str, Any]:
        self.repair_cpu += cpu
        self.repair_wall += wall
        record: dict[str, Any] = {"kind": kind, "answer": answer, "wall_s": wall, "cpu_s": cpu, **extra}
        if new_plan is not None:
            self.counts[kind] += 1
            record["plan"] = plan_text(new_plan)
            record["stability_previous"] = stability(items(self.plan), items(new_plan), self.config.costs)
            record["stability_original"] = stability(items(self.original), items(new_plan), self.config.costs)
        self.repairs.append(record)
        return record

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

    def reconfigure(self, state: State, i: int) -> tuple[Plan | None, dict[str, Any]]:
        wall0, cpu0 = time.perf_counter(), _cpu()
        result, new = self.recon(
            state, i, self.deviation.factors(self.config.reserve), self.config.recon_budget_s
        )
        wall, cpu = time.perf_counter() - wall0, _cpu() - cpu0
        extra = {
            "changed": result.changed,
            "optimal": result.optimal,
            "conflict": list(result.conflict),
            "variables": result.stats.get("numeric_variables"),
            "constraints": result.stats.get("constraints"),
        }
        answer = Answer.RECONFIGURED.value if new is not None else result.status.value
        return new, self._record("reconfigure", answer, new, wall, cpu, extra)

    def keep_reserve(self, state: State, i: int, trace: tuple[State, ...]) -> dict[str, Any] | None:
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
        extra = {
            "changed": result.changed,
            "optimal": result.optimal,
            "proactive": True,
            "detail": result.detail,
        }
        record = self._record(
            "reconfigure", "reconfigured" if new is not None else "reserve-short", new, wall, cpu, extra
        )
        if new is not None:
            self.plan = new
        return record

    def replan(self, state: State, i: int) -> tuple[Plan | None, dict[str, Any]]:
        wall0, cpu0 = time.perf_counter(), _cpu()
        if self.config.kernel_replanning and self.kernels is not None:
            patched = self.kernels.replan(self.task, self.plan, state, i, self.config)
            if patched is not None:
                wall, cpu = time.perf_counter() - wall0, _cpu() - cpu0
                return patched, self._record("kernel-replan", "solved", patched, wall, cpu, {})
        planner = make_planner(self.config.planner, command=self.config.planner_cmd)
        result = planner.solve(self.task, state, self.task.goal, self.config.replan_budget)
        wall, cpu = time.perf_counter() - wall0, _cpu() - cpu0
        new: Plan | None = None
        if result.status is PlanStatus.SOLVED:
            candidate = self.plan[:i] + result.plan
            if predict(self.task, candidate, state, i).status is Status.VALID:
                new = candidate
        answer = (
            result.status.value
            if new is not None or result.status is not PlanStatus.SOLVED
            else "invalid-plan"
        )
        extra = {"planner": result.planner, "expanded": result.expanded, "length": len(result.plan)}
        return new, self._record("replan", answer, new, wall, cpu, extra)

    # ------------------------------------------------------------ the loop
    def describe(
        self, event: dict[str, Any], prediction: Prediction, state: State, i: int, reserve: bool
    ) -> None:
        """Add to a step's event what its report needs: predicted values, the failing values, the reserve.

        The predicted values of the tracked fluents to the plan's end are
        logged at the first step and at every impasse; the reserve's room
        whenever the reserve is on.
        """
        impasse = prediction.status is not Status.VALID
        if not (impasse or i == 0 or reserve):
            return
        trace = prediction.trace
        if trace is None or self.config.kernel_monitoring:
            trace = predicted_trace(self.task, self.plan, state, i)
        if impasse or i == 0:
            event["predicted"] = bounds.predicted_json(self.task, trace, self.tracked)
        if prediction.failure is not None and event["failure"] is not None:
            values = bounds.failure_values(self.task, self.plan, trace, i, prediction.failure)
            if values is not None:
                event["failure"]["values"] = values
        if reserve:
            event["reserve_room"] = bounds.reserve_room(
                self.task, trace, self.deviation.factors(self.config.reserve)
            )

    def run(self) -> RunSummary:
        cfg = self.config
        self.log.write(
            {
                "event": "start",
                "config": cfg.as_json(),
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
        )
        i = 0
        state = self.task.init
        reason = ""
        outcome = "failure"
        while True:
            obs = self.env.observe()
            task, state = bind_observation(self.task, obs)
            if task is not self.task:  # a static fact changed: the model follows the world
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
            event: dict[str, Any] = {
                "event": "step",
                "executed": i,
                "observed": dynamic_json(self.task, state),
            }
            if goal_violation(self.task, state) is None:
                outcome = "success"
                reason = (
                    "goal reached"
                    if i == len(self.plan)
                    else f"goal reached early, after {i} of {len(self.plan)} steps"
                )
                event["status"] = "goal"
                self.log.write(event)
                break
            keeps_reserve = cfg.reconfigures and cfg.reserve > 0
            prediction = self.predict(state, i, trace=keeps_reserve)
            event["status"] = prediction.status.value
            event["failure"] = prediction.failure.as_json() if prediction.failure else None
            self.describe(event, prediction, state, i, keeps_reserve)
            if prediction.status is Status.VALID:
                if i >= len(self.plan):  # cannot happen: a valid empty rest means the goal holds
                    reason = "plan finished without reaching the goal"
                    self.log.write(event)
                    break
                after: State | None = None
                if keeps_reserve:
                    trace = prediction.trace or predicted_trace(self.task, self.plan, state, i)
                    attempt = self.keep_reserve(state, i, trace)
                    if attempt is not None:
                        event["reserve"] = attempt
                        if attempt["answer"] == "reconfigured":  # the plan changed: its new prediction
                            trace = predicted_trace(self.task, self.plan, state, i)
                            attempt["predicted"] = bounds.predicted_json(self.task, trace, self.tracked)
                    after = trace[1]
                step = self.plan[i]
                event["preconditions"] = [
                    bounds.condition_json(self.task, c) for c in step.modality.preconditions
                ]
                try:
                    if cfg.acts and _durative(self.env, step):
                        from flexrr.acts.supervision import supervise_step

                        durative = supervise_step(self, state, i, step)
                        event["acts"] = durative.outcome
                        if not durative.completed:  # an abort is a failure that goes to replanning (§9.4)
                            event["execute"] = step.text()
                            self.log.write(event)
                            continue
                    else:
                        self.env.execute(step)
                except ExecutionError as exc:
                    event["error"] = str(exc)
                    self.log.write(event)
                    reason = f"environment error: {exc}"
                    break
                event["execute"] = step.text()
                self.log.write(event)
                if after is not None:
                    self.pending = (state, after)
                i += 1
                continue
            if sum(not r.get("proactive") for r in self.repairs) >= cfg.max_repairs:
                self.log.write(event)
                reason = f"more than {cfg.max_repairs} repairs"
                break
            new: Plan | None = None
            repairs: list[dict[str, Any]] = []
            if prediction.status is Status.PARTIALLY_VALID and cfg.reconfigures:
                new, record = self.reconfigure(state, i)
                repairs.append(record)
            if new is None and cfg.replans:
                new, record = self.replan(state, i)
                repairs.append(record)
            event["repairs"] = repairs
            if new is not None:
                trace = predicted_trace(self.task, new, state, i)
                repairs[-1]["predicted"] = bounds.predicted_json(self.task, trace, self.tracked)
            self.log.write(event)
            if new is None:
                reason = _no_repair_reason(repairs)
                if prediction.status is Status.INVALID and not cfg.replans:
                    reason = "the plan is invalid and this configuration does not replan"
                break
            self.plan = new
        final_stability = (
            stability(items(self.original), items(self.plan[:i]), cfg.costs) if outcome == "success" else 0.0
        )
        summary = RunSummary(
            outcome=outcome,
            reason=reason,
            steps=i,
            reconfigurations=self.counts["reconfigure"],
            replans=self.counts["replan"],
            kernel_replans=self.counts["kernel-replan"],
            repair_cpu_s=self.repair_cpu,
            repair_wall_s=self.repair_wall,
            stability=final_stability,
            final_state=state_to_json(self.task, state),
            executed=tuple(s.text() for s in self.plan[:i]),
            repairs=tuple(self.repairs),
        )
        self.log.write({"event": "summary", **summary.as_json(), "executed": list(summary.executed)})
        return summary


def _no_repair_reason(repairs: list[dict[str, Any]]) -> str:
    """Why no repair came back, from the last attempt's answer: proven impossible, or out of budget."""
    last = repairs[-1] if repairs else {}
    answer = last.get("answer")
    if last.get("kind") == "reconfigure":
        if answer == "infeasible":
            return "ReCon proved that no reconfiguration exists"
        if answer == "timeout":
            return "ReCon found no reconfiguration within the budget"
        return f"ReCon found no reconfiguration ({answer})"
    if answer == "unsolvable":
        return "the replanner proved the goal unreachable from the observed state"
    if answer == "timeout":
        return "no repair within the budget"
    return f"no repair ({last.get('kind', 'none')}: {answer})"


def _durative(env: Environment, step: Step) -> bool:
    """A step ActS supervises: an action with an over-all condition, in an environment that can start it."""
    a = step.action
    return hasattr(env, "start") and bool(a.over_all_num or a.over_all_pos or a.over_all_neg)


def _kernel_support() -> Any:
    import importlib

    try:
        module = importlib.import_module("flexrr.kernel.support")
    except ImportError as exc:
        raise FlexrrError(f"kernel monitoring is not available: {exc}") from None
    return module.SupervisorSupport()


def supervise(
    task: Task, plan: Plan, env: Environment, config: Config = Config(), log: EventLog | None = None
) -> RunSummary:
    """Run ``plan`` in ``env`` under FLEX-RR (or FLEX-R / FLEX-REPLAN, per ``config.mode``)."""
    return Supervisor(task, plan, env, config, log).run()
