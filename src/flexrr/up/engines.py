"""flexrr's engines for Unified Planning: ``flexrr`` (OneshotPlanner and PlanValidator) and ``flexrr-repair``.

Every engine converts the UP problem directly (:mod:`flexrr.up.convert`); a
problem flexrr cannot express gets ``UNSUPPORTED_PROBLEM`` (planner,
repairer) or ``UNKNOWN`` (validator) with the reason in the log messages,
never an exception. Plans come back as UP sequential plans of the problem's
own (flattened) actions: the IPC/VAL form.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import IO, Any, ClassVar

import unified_planning.engines as upe
from unified_planning.engines import mixins
from unified_planning.engines.results import (
    FailedValidationReason,
    LogLevel,
    LogMessage,
    PlanGenerationResult,
    PlanGenerationResultStatus,
    ValidationResult,
    ValidationResultStatus,
)
from unified_planning.plans import PlanKind

from flexrr.errors import FlexrrError, InputError
from flexrr.plan.planner import SEARCHES, PlanResult, PlanStatus, plan
from flexrr.recon.reconfigure import reconfigure
from flexrr.recon.result import Answer
from flexrr.simulate.predict import Prediction, predict
from flexrr.supervise.stability import items, stability
from flexrr.task.plan import Plan
from flexrr.up import kind as k
from flexrr.up.convert import Converted, Unsupported, from_up, plan_from_up, plan_to_up, read_modality_map

#: UP's timeout None means no limit; flexrr's planner needs a number.
NO_LIMIT_S = 3600.0

CREDITS = upe.Credits(
    name="flexrr",
    author="the flexrr authors",
    contact="see the flexrr README",
    website="https://pypi.org/project/flexrr/",
    license="MIT",
    short_description="Numeric planning, plan prediction and FLEX-RR plan repair (reconfigure, then replan).",
    long_description="flexrr's built-in numeric planner (greedy best-first search with a numeric relaxation "
    "heuristic), its predictor as a plan validator, and FLEX-RR's repair: change the execution modalities "
    "of the plan with the fewest changes (ReCon) and replan only when no reconfiguration exists.",
)

_PLAN_STATUS = {
    PlanStatus.SOLVED: PlanGenerationResultStatus.SOLVED_SATISFICING,
    PlanStatus.UNSOLVABLE: PlanGenerationResultStatus.UNSOLVABLE_PROVEN,
    PlanStatus.TIMEOUT: PlanGenerationResultStatus.TIMEOUT,
}


def _log(level: Any, text: str) -> LogMessage:
    return LogMessage(level, text)


def _unsupported(name: str, reason: str, metrics: dict[str, str] | None = None) -> PlanGenerationResult:
    return PlanGenerationResult(
        PlanGenerationResultStatus.UNSUPPORTED_PROBLEM,
        None,
        name,
        metrics=metrics,
        log_messages=[_log(LogLevel.ERROR, reason)],
    )


def _convert(problem: Any, modalities: bool | Mapping[str, tuple[str, str]] = False) -> Converted | str:
    """The converted problem, or why flexrr cannot take it."""
    try:
        return from_up(problem, modalities=modalities)
    except Unsupported as exc:
        return str(exc)
    except FlexrrError as exc:  # grounding rejected it (an undefined static fluent a step reads, ...)
        return f"flexrr cannot ground the problem: {exc}"


class _Common(upe.Engine):  # type: ignore[misc]
    """What the flexrr engines share: the supported kind, the credits, the options.

    ``ADL``: the engine takes disjunctions, quantifiers and conditional effects
    (:data:`flexrr.up.kind.ADL`); the planner and the predictor do, ReCon does not.
    """

    ADL: ClassVar[bool] = False

    def __init__(self, **options: Any) -> None:
        upe.Engine.__init__(self)
        self.search = str(options.get("search", "gbfs"))
        if self.search not in SEARCHES:
            raise ValueError(f"unknown search '{self.search}' (known: {', '.join(SEARCHES)})")

    @classmethod
    def supported_kind(cls) -> Any:
        return k.supported_kind(adl=cls.ADL)

    @classmethod
    def supports(cls, problem_kind: Any) -> bool:
        return bool(problem_kind <= k.supported_kind(adl=cls.ADL))

    @staticmethod
    def supports_plan(plan_kind: Any) -> bool:
        return bool(plan_kind == PlanKind.SEQUENTIAL_PLAN)

    @staticmethod
    def get_credits(**kwargs: Any) -> Any:
        return CREDITS


class FlexrrEngine(_Common, mixins.OneshotPlannerMixin, mixins.PlanValidatorMixin):  # type: ignore[misc]
    """``flexrr``: the built-in numeric planner (OneshotPlanner) and the predictor (PlanValidator).

    Options: ``search`` (``gbfs`` the default, ``wastar``, ``astar``). Disjunctive and
    quantified conditions and conditional effects are compiled at grounding.
    """

    ADL = True

    def __init__(self, **options: Any) -> None:
        _Common.__init__(self, **options)
        mixins.OneshotPlannerMixin.__init__(self)
        mixins.PlanValidatorMixin.__init__(self)

    @property
    def name(self) -> str:
        return "flexrr"

    @staticmethod
    def satisfies(optimality_guarantee: Any) -> bool:
        return False  # satisficing: plans are valid, not optimal

    def _solve(
        self,
        problem: Any,
        heuristic: Any = None,
        timeout: float | None = None,
        output_stream: IO[str] | None = None,
    ) -> PlanGenerationResult:
        t0 = time.perf_counter()
        notes: list[LogMessage] = []
        if heuristic is not None:
            notes.append(_log(LogLevel.WARNING, "flexrr uses its own heuristic: the one given is ignored"))
        converted = _convert(problem)
        convert_s = time.perf_counter() - t0
        if isinstance(converted, str):
            return _unsupported(self.name, converted, {"conversion_time": f"{convert_s:.6f}"})
        budget = (NO_LIMIT_S if timeout is None else float(timeout)) - convert_s
        if budget <= 0:
            return PlanGenerationResult(PlanGenerationResultStatus.TIMEOUT, None, self.name)
        result = plan(converted.task, search=self.search, timeout_s=budget)
        return self._planned(problem, converted, result, convert_s, notes, output_stream)

    def _planned(
        self,
        problem: Any,
        converted: Converted,
        result: PlanResult,
        convert_s: float,
        notes: list[LogMessage],
        output_stream: IO[str] | None,
    ) -> PlanGenerationResult:
        metrics = {
            "engine_internal_time": f"{result.time_s:.6f}",
            "conversion_time": f"{convert_s:.6f}",
            "expanded": str(result.expanded),
            "generated": str(result.generated),
            "evaluated": str(result.evaluated),
            "search": self.search,
        }
        status = _PLAN_STATUS[result.status]
        line = f"flexrr {self.search}: {result.status.value}, {len(result.plan)} steps, {result.expanded} expanded"
        notes.append(_log(LogLevel.INFO, line + (f" ({result.detail})" if result.detail else "")))
        if result.status is not PlanStatus.SOLVED:
            return PlanGenerationResult(status, None, self.name, metrics=metrics, log_messages=notes)
        check = predict(converted.task, result.plan)
        if not check.valid:
            why = check.failure.describe() if check.failure else check.status.value
            notes.append(_log(LogLevel.ERROR, f"the plan found is not valid by the predictor: {why}"))
            return PlanGenerationResult(
                PlanGenerationResultStatus.INTERNAL_ERROR,
                None,
                self.name,
                metrics=metrics,
                log_messages=notes,
            )
        up_plan = plan_to_up(converted, result.plan)
        if output_stream is not None:
            output_stream.write("".join(f"{a}\n" for a in up_plan.actions))
        return PlanGenerationResult(status, up_plan, self.name, metrics=metrics, log_messages=notes)

    def _validate(self, problem: Any, plan: Any) -> ValidationResult:
        converted = _convert(problem)
        if isinstance(converted, str):
            return ValidationResult(
                ValidationResultStatus.UNKNOWN, self.name, [_log(LogLevel.ERROR, converted)]
            )
        try:
            bound = plan_from_up(converted, plan)
        except Unsupported as exc:
            return ValidationResult(
                ValidationResultStatus.UNKNOWN, self.name, [_log(LogLevel.ERROR, str(exc))]
            )
        except InputError as exc:  # a step names an action or object this problem does not have
            return ValidationResult(
                ValidationResultStatus.INVALID,
                self.name,
                [_log(LogLevel.INFO, f"the plan is not a plan of this problem: {exc.message}")],
                reason=FailedValidationReason.INAPPLICABLE_ACTION,
            )
        return validation_result(self.name, predict(converted.task, bound), plan)


def validation_result(name: str, prediction: Prediction, up_plan: Any) -> ValidationResult:
    """The predictor's answer as UP's: the failing condition and step (1-based, as UP counts) in the log."""
    if prediction.valid:
        return ValidationResult(ValidationResultStatus.VALID, name, [_log(LogLevel.INFO, "valid")])
    failure = prediction.failure
    if failure is None or failure.step is None:
        text = failure.describe() if failure else prediction.status.value
        return ValidationResult(
            ValidationResultStatus.INVALID,
            name,
            [_log(LogLevel.INFO, f"{prediction.status.value}: {text}")],
            reason=FailedValidationReason.UNSATISFIED_GOALS,
        )
    text = (
        f"{prediction.status.value}: step {failure.step + 1} of the plan, {up_plan.actions[failure.step]}: "
        f"{failure.kind} condition {failure.condition} does not hold"
    )
    return ValidationResult(
        ValidationResultStatus.INVALID,
        name,
        [_log(LogLevel.INFO, text)],
        reason=FailedValidationReason.INAPPLICABLE_ACTION,
        inapplicable_action=up_plan.actions[failure.step],
    )


@dataclass(frozen=True)
class Repair:
    """What ``flexrr-repair`` did: ``kind`` none / reconfigure / replan, the new plan, its stability."""

    kind: str
    plan: Plan | None
    stability: float | None
    changed: int | None
    detail: str
    replan: PlanStatus | None = None  # the planner's answer, when it ran


class FlexrrRepairer(_Common, mixins.PlanRepairerMixin):  # type: ignore[misc]
    """``flexrr-repair``: FLEX-RR's repair of a plan that no longer works from the problem's initial state.

    First ReCon: change the plan's modalities, as few as possible (of the
    fewest, the one leaving the goals the most room); only when no
    reconfiguration exists (or the plan is propositionally broken), replan
    from the initial state with the built-in planner. The modality groups
    of the flattened UP actions are recovered by compacting (actions with the
    same parameters and propositional part are modalities of one action), or
    from ``modality_map`` (the JSON of ``flexrr flatten --map``, or a dict
    flat name → (action, modality)). Options: ``recon_timeout`` (30 s),
    ``replan_timeout`` (170 s), ``backend`` (ReCon's, ``auto``), ``search``.
    """

    def __init__(self, **options: Any) -> None:
        _Common.__init__(self, **options)
        mixins.PlanRepairerMixin.__init__(self)
        self.recon_timeout = float(options.get("recon_timeout", 30.0))
        self.replan_timeout = float(options.get("replan_timeout", 170.0))
        self.backend = str(options.get("backend", "auto"))
        given = options.get("modality_map")
        self.modality_map: bool | Mapping[str, tuple[str, str]] = (
            True if given is None else (read_modality_map(given) if isinstance(given, str) else dict(given))
        )

    @property
    def name(self) -> str:
        return "flexrr-repair"

    def _repair(self, problem: Any, plan: Any) -> PlanGenerationResult:
        t0 = time.perf_counter()
        adl = [f for f in k.unsupported_features(problem.kind, adl=False) if f in k.REPAIR_WHY_NOT]
        if adl:  # past UP's kind check (skip_checks): say why rather than replan blindly
            why = "; ".join(f"{f}: {k.REPAIR_WHY_NOT[f]}" for f in adl)
            return _unsupported(self.name, f"flexrr-repair does not support {why} (the flexrr planner does)")
        converted = _convert(problem, self.modality_map)
        if isinstance(converted, str):
            return _unsupported(self.name, converted)
        try:
            bound = plan_from_up(converted, plan)
        except Unsupported as exc:
            return _unsupported(self.name, str(exc))
        except InputError as exc:
            bound = None
            notes = [
                _log(LogLevel.INFO, f"the plan is not a plan of this problem ({exc.message}): replanning")
            ]
        else:
            notes = []
        done = self.repair_plan(converted, bound)
        metrics = {
            "engine_internal_time": f"{time.perf_counter() - t0:.6f}",
            "repair": done.kind,
            "stability": "" if done.stability is None else f"{done.stability:.6f}",
            "changed": "" if done.changed is None else str(done.changed),
        }
        notes.append(_log(LogLevel.INFO, done.detail))
        if done.plan is None:
            status = (
                PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY
                if done.replan is None
                else _PLAN_STATUS[done.replan]
            )
            return PlanGenerationResult(status, None, self.name, metrics=metrics, log_messages=notes)
        return PlanGenerationResult(
            PlanGenerationResultStatus.SOLVED_SATISFICING,
            plan_to_up(converted, done.plan),
            self.name,
            metrics=metrics,
            log_messages=notes,
        )

    def repair_plan(self, converted: Converted, bound: Plan | None) -> Repair:
        """Reconfigure ``bound`` from the initial state if it can be, else replan (``bound`` None: replan)."""
        task = converted.task
        if bound is not None:
            prediction = predict(task, bound)
            if prediction.valid:
                return Repair("none", bound, 1.0, 0, "the plan is valid: nothing to repair")
            try:
                result = reconfigure(
                    task,
                    bound,
                    0,
                    task.init,
                    backend=self.backend,
                    timeout_s=self.recon_timeout,
                    most_slack=True,
                )
            except (
                InputError
            ) as exc:  # a disjunction the kind does not show (an iff, x != c): ReCon refuses it
                why = f"no reconfiguration ({exc.message})"
            else:
                if result.status is Answer.RECONFIGURED and result.plan is not None:
                    s = stability(items(bound), items(result.plan))
                    text = f"reconfigured: {result.changed} modality change(s), stability {s:.3f} vs the input plan"
                    return Repair("reconfigure", result.plan, s, result.changed, text)
                why = f"no reconfiguration ({result.status.value}{': ' + result.detail if result.detail else ''})"
        else:
            why = "no plan to reconfigure"
        found = plan(task, search=self.search, timeout_s=self.replan_timeout)
        if found.status is not PlanStatus.SOLVED:
            return Repair(
                "replan", None, None, None, f"{why}; replanning: {found.status.value}", found.status
            )
        kept = stability(items(bound), items(found.plan)) if bound is not None else None
        text = f"{why}; replanned: {len(found.plan)} steps" + (
            f", stability {kept:.3f} vs the input plan" if kept is not None else ""
        )
        return Repair("replan", found.plan, kept, None, text, found.status)
