"""What the supervisor produces, as typed records: repairs, step records, the run summary.

In the style of Unified Planning's ``engines/results.py``: frozen dataclasses
with enums for every answer. JSON is made only at the event log
(:mod:`flexrr.supervise.log`, through :meth:`as_json`) and read back into the
same types (:meth:`from_json`), so the narrator, the campaigns' jobs and the
report read attributes, never keys. The JSON is the log's format of old: a
key the log never had is never written, one it had is written as before.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum

from flexrr.plan.planner import PlanStatus
from flexrr.recon.result import Answer
from flexrr.simulate.predict import Status

#: A JSON document of the log that the supervisor copies as it is (a state, a series, a condition).
JsonObject = Mapping[str, object]


class Outcome(StrEnum):
    SUCCESS = "success"
    FAILURE = "failure"


class RepairKind(StrEnum):
    RECONFIGURE = "reconfigure"
    REPLAN = "replan"
    KERNEL_REPLAN = "kernel-replan"


class RepairAnswer(StrEnum):
    """Every answer a repair attempt records: ReCon's, the planner's, and the supervisor's own."""

    RECONFIGURED = "reconfigured"
    INFEASIBLE = "infeasible"
    TIMEOUT = "timeout"
    ALREADY_VALID = "already-valid"
    INVALID = "invalid"
    UNSUPPORTED = "unsupported"
    #: A proactive reconfiguration found nothing that keeps more of the reserve than the plan does.
    RESERVE_SHORT = "reserve-short"
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    #: The planner's plan, spliced after the executed prefix, is not predicted valid.
    INVALID_PLAN = "invalid-plan"

    @classmethod
    def of_recon(cls, answer: Answer) -> RepairAnswer:
        return cls(answer.value)

    @classmethod
    def of_plan(cls, status: PlanStatus) -> RepairAnswer:
        return cls(status.value)


class StepStatus(StrEnum):
    """A step record's status: the goal holds, or the plan's predicted status from the observed state."""

    GOAL = "goal"
    VALID = "valid"
    PARTIALLY_VALID = "partially-valid"
    INVALID = "invalid"

    @classmethod
    def of(cls, status: Status) -> StepStatus:
        return cls(status.value)


@dataclass(frozen=True, slots=True)
class ReconDetails:
    """A reactive reconfiguration's figures: changed modalities, optimality, conflict, the encoding's size."""

    changed: int | None
    optimal: bool | None
    conflict: tuple[str, ...]
    variables: object
    constraints: object

    def as_json(self) -> dict[str, object]:
        return {
            "changed": self.changed,
            "optimal": self.optimal,
            "conflict": list(self.conflict),
            "variables": self.variables,
            "constraints": self.constraints,
        }


@dataclass(frozen=True, slots=True)
class ReserveDetails:
    """A proactive reconfiguration's figures (before a step of a valid plan short of its reserve)."""

    changed: int | None
    optimal: bool | None
    detail: str

    def as_json(self) -> dict[str, object]:
        return {"changed": self.changed, "optimal": self.optimal, "proactive": True, "detail": self.detail}


@dataclass(frozen=True, slots=True)
class ReplanDetails:
    """A replan's figures: the planner, the states it expanded, the length of its plan."""

    planner: str
    expanded: int
    length: int

    def as_json(self) -> dict[str, object]:
        return {"planner": self.planner, "expanded": self.expanded, "length": self.length}


RepairDetails = ReconDetails | ReserveDetails | ReplanDetails


@dataclass(frozen=True, slots=True)
class Repair:
    """One repair attempt: its kind and answer, its times, and, when it gave a plan, that plan and its stability."""

    kind: RepairKind
    answer: RepairAnswer
    wall_s: float
    cpu_s: float
    details: RepairDetails | None = None
    #: The whole new plan (``plan_text``), when the attempt gave one.
    plan: str | None = None
    stability_previous: float | None = None
    stability_original: float | None = None
    #: The tracked fluents' predicted values under the new plan (``bounds.predicted_json``).
    predicted: JsonObject | None = None
    #: CPU seconds on a fine clock (the campaigns' ``TimedSupervisor``).
    cpu_fine_s: float | None = None

    @property
    def proactive(self) -> bool:
        return isinstance(self.details, ReserveDetails)

    @property
    def adopted(self) -> bool:
        return self.plan is not None

    def as_json(self) -> dict[str, object]:
        doc: dict[str, object] = {
            "kind": self.kind.value,
            "answer": self.answer.value,
            "wall_s": self.wall_s,
            "cpu_s": self.cpu_s,
        }
        if self.details is not None:
            doc.update(self.details.as_json())
        if self.plan is not None:
            doc["plan"] = self.plan
            doc["stability_previous"] = self.stability_previous
            doc["stability_original"] = self.stability_original
        if self.predicted is not None:
            doc["predicted"] = self.predicted
        if self.cpu_fine_s is not None:
            doc["cpu_fine_s"] = self.cpu_fine_s
        return doc

    @classmethod
    def from_json(cls, doc: JsonObject) -> Repair:
        details: RepairDetails | None = None
        if doc.get("proactive"):
            details = ReserveDetails(
                _int(doc.get("changed")), _bool(doc.get("optimal")), str(doc.get("detail", ""))
            )
        elif "conflict" in doc:
            conflict = doc.get("conflict")
            details = ReconDetails(
                _int(doc.get("changed")),
                _bool(doc.get("optimal")),
                tuple(str(c) for c in conflict) if isinstance(conflict, list) else (),
                doc.get("variables"),
                doc.get("constraints"),
            )
        elif "planner" in doc:
            details = ReplanDetails(
                str(doc["planner"]), _int(doc.get("expanded")) or 0, _int(doc.get("length")) or 0
            )
        plan = doc.get("plan")
        predicted = doc.get("predicted")
        return cls(
            kind=RepairKind(str(doc["kind"])),
            answer=RepairAnswer(str(doc["answer"])),
            wall_s=_float(doc.get("wall_s")) or 0.0,
            cpu_s=_float(doc.get("cpu_s")) or 0.0,
            details=details,
            plan=plan if isinstance(plan, str) else None,
            stability_previous=_float(doc.get("stability_previous")),
            stability_original=_float(doc.get("stability_original")),
            predicted=predicted if isinstance(predicted, Mapping) else None,
            cpu_fine_s=_float(doc.get("cpu_fine_s")),
        )


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One supervision step (a ``step`` line of the log): what was observed, predicted, repaired and executed.

    ``None`` marks a part the step did not have (its key is absent from the
    log); ``failure`` is present (``null`` when none) on every step that is
    not the goal.
    """

    executed: int
    observed: JsonObject
    status: StepStatus
    failure: JsonObject | None = None
    predicted: JsonObject | None = None
    reserve_room: tuple[float | None, ...] | None = None
    #: The proactive reconfiguration attempted before this step.
    reserve: Repair | None = None
    preconditions: tuple[JsonObject, ...] | None = None
    #: ActS's outcome for a durative step ("completed" | "aborted").
    acts: str | None = None
    execute: str | None = None
    error: str | None = None
    repairs: tuple[Repair, ...] | None = None

    def as_json(self) -> dict[str, object]:
        doc: dict[str, object] = {
            "event": "step",
            "executed": self.executed,
            "observed": self.observed,
            "status": self.status.value,
        }
        if self.status is not StepStatus.GOAL:
            doc["failure"] = self.failure
        optional: dict[str, object | None] = {
            "predicted": self.predicted,
            "reserve_room": None if self.reserve_room is None else list(self.reserve_room),
            "reserve": None if self.reserve is None else self.reserve.as_json(),
            "preconditions": None if self.preconditions is None else list(self.preconditions),
            "acts": self.acts,
            "execute": self.execute,
            "error": self.error,
            "repairs": None if self.repairs is None else [r.as_json() for r in self.repairs],
        }
        doc.update({k: v for k, v in optional.items() if v is not None})
        return doc

    @classmethod
    def from_json(cls, doc: JsonObject) -> StepRecord:
        room, reserve, pre, repairs = (
            doc.get(k) for k in ("reserve_room", "reserve", "preconditions", "repairs")
        )
        return cls(
            executed=_int(doc.get("executed")) or 0,
            observed=_mapping(doc.get("observed")) or {},
            status=StepStatus(str(doc["status"])),
            failure=_mapping(doc.get("failure")),
            predicted=_mapping(doc.get("predicted")),
            reserve_room=tuple(_float(v) for v in room) if isinstance(room, list) else None,
            reserve=Repair.from_json(reserve) if isinstance(reserve, Mapping) else None,
            preconditions=tuple(c for c in pre if isinstance(c, Mapping)) if isinstance(pre, list) else None,
            acts=_str(doc.get("acts")),
            execute=_str(doc.get("execute")),
            error=_str(doc.get("error")),
            repairs=tuple(Repair.from_json(r) for r in repairs if isinstance(r, Mapping))
            if isinstance(repairs, list)
            else None,
        )


@dataclass(frozen=True, slots=True)
class RunSummary:
    """How a run ended (the ``summary`` line of the log); ``repairs``: every attempt, in order."""

    outcome: Outcome
    reason: str
    steps: int
    reconfigurations: int
    replans: int
    kernel_replans: int
    repair_cpu_s: float
    repair_wall_s: float
    stability: float
    final_state: JsonObject
    executed: tuple[str, ...]
    repairs: tuple[Repair, ...] = ()

    def as_json(self) -> dict[str, object]:
        return {
            "outcome": self.outcome.value,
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

    @classmethod
    def from_json(cls, doc: JsonObject) -> RunSummary:
        """A ``summary`` line read back (its ``repairs`` are on the step lines, not here)."""
        executed = doc.get("executed")
        return cls(
            outcome=Outcome(str(doc["outcome"])),
            reason=str(doc.get("reason", "")),
            steps=_int(doc.get("steps")) or 0,
            reconfigurations=_int(doc.get("reconfigurations")) or 0,
            replans=_int(doc.get("replans")) or 0,
            kernel_replans=_int(doc.get("kernel_replans")) or 0,
            repair_cpu_s=_float(doc.get("repair_cpu_s")) or 0.0,
            repair_wall_s=_float(doc.get("repair_wall_s")) or 0.0,
            stability=_float(doc.get("stability")) or 0.0,
            final_state=_mapping(doc.get("final_state")) or {},
            executed=tuple(str(s) for s in executed) if isinstance(executed, list) else (),
        )

    def event_json(self) -> dict[str, object]:
        """The ``summary`` line of the log."""
        return {"event": "summary", **self.as_json(), "executed": list(self.executed)}


def _float(v: object) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None


def _int(v: object) -> int | None:
    return v if isinstance(v, int) and not isinstance(v, bool) else None


def _bool(v: object) -> bool | None:
    return v if isinstance(v, bool) else None


def _str(v: object) -> str | None:
    return v if isinstance(v, str) else None


def _mapping(v: object) -> JsonObject | None:
    return v if isinstance(v, Mapping) else None
