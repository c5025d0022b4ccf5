"""A campaign's result, one row of the ``runs`` table, as a typed record: :class:`RunRow` and its stats.

Jobs (:mod:`flexrr.experiment.jobs` and the campaigns' own modules) return a
:class:`RunRow`; the campaign engine, the summaries, the bench scripts and
:mod:`flexrr.figures` read its attributes. JSON is made only where a row
leaves a process or goes into SQLite: :meth:`RunRow.as_json` /
:meth:`RunRow.from_json` at the worker's pipe (a Dask future carries the
record itself, pickled), :mod:`flexrr.experiment.store` for the database. The JSON is the table's
format of old: a key a row never had is never written, one it had is written
as before (the ``stats`` column's keys included).

``stats`` holds what a campaign records beyond the columns, one type per
campaign (:data:`STATS_OF`): :class:`CompetenceStats`, :class:`ScalingStats`,
:class:`KernelStats`, :class:`ActsStats`, :class:`ReconScalingStats`,
:class:`PlannerStats`; an ``error`` row has :class:`ErrorStats`, anything
else (a test's campaign, a stored cell of another shape) :class:`OtherStats`.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from enum import StrEnum

#: A JSON object as read from a row's cell or a worker's line (values still to be checked).
JsonObject = Mapping[str, object]
#: What ``seed_info`` records: where the randomness of a row came from (flat JSON scalars).
SeedInfo = Mapping[str, str | int | float | None]


class RowOutcome(StrEnum):
    """Every outcome a row has, over all campaigns."""

    # §7.2 competence and reserve (the supervisor's Outcome); the runner's test job
    SUCCESS = "success"
    FAILURE = "failure"
    # §7.3/§7.4 scaling, optimise and recon-scaling (ReCon's Answer; not-proven: optimum not proven)
    RECONFIGURED = "reconfigured"
    INFEASIBLE = "infeasible"
    ALREADY_VALID = "already-valid"
    INVALID = "invalid"  # also the planner campaign: a plan the predictor refutes
    UNSUPPORTED = "unsupported"
    NOT_PROVEN = "not-proven"
    # §8.5 kernel-replanning; the planner campaign (PlanStatus and over-budget)
    SOLVED = "solved"
    UNSOLVED = "unsolved"
    UNSOLVABLE = "unsolvable"
    OVER_BUDGET = "over-budget"
    # §9.6 acts: every drive of the batch ran, or the terrain had fewer missions
    DONE = "done"
    SHORT = "short"
    # any campaign: no answer within the budget or the hard limit; an exception or a dead worker
    TIMEOUT = "timeout"
    ERROR = "error"


def _float(v: object) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None


def _int(v: object) -> int | None:
    return v if isinstance(v, int) and not isinstance(v, bool) else None


def _str(v: object) -> str | None:
    return v if isinstance(v, str) else None


def _bool(v: object) -> bool | None:
    return v if isinstance(v, bool) else None


def _need(doc: JsonObject, key: str) -> object:
    if key not in doc:
        raise ValueError(f"no '{key}'")
    return doc[key]


def _mapping(v: object) -> JsonObject:
    if not isinstance(v, Mapping):
        raise ValueError(f"not an object: {v!r}")
    return v


def _list(v: object) -> list[object]:
    if not isinstance(v, list):
        raise ValueError(f"not a list: {v!r}")
    return v


# ---------------------------------------------------------------------------------------- stats


@dataclass(frozen=True, slots=True)
class Proactive:
    """Reconfigurations before a step of a valid plan short of its reserve (not impasses)."""

    attempts: int
    reconfigured: int
    cpu_s: float


@dataclass(frozen=True, slots=True)
class CompetenceStats:
    """§7.2 (``competence``, ``competence-tight``, ``reserve``): the repairs' calls and CPU, how the run ended.

    ``calls`` counts the repair calls by kind and answer (``RepairKind`` →
    ``RepairAnswer`` values, as strings: the keys of the stored JSON).
    """

    calls: Mapping[str, Mapping[str, int]]
    recon_cpu_s: float
    replan_cpu_s: float
    supervisor_cpu_s: float
    repair_wall_s: float
    via_replan: bool
    proactive: Proactive
    first_partial: int | None
    end: str | None
    recon_budget_s: float
    replan_budget_s: float

    def calls_of(self, kind: str, answer: str) -> int:
        return self.calls.get(kind, {}).get(answer, 0)

    def as_json(self) -> dict[str, object]:
        doc: dict[str, object] = {f.name: getattr(self, f.name) for f in fields(self)}
        doc["calls"] = {k: dict(v) for k, v in self.calls.items()}
        p = self.proactive
        doc["proactive"] = {"attempts": p.attempts, "reconfigured": p.reconfigured, "cpu_s": p.cpu_s}
        return doc

    @classmethod
    def from_json(cls, doc: JsonObject) -> CompetenceStats:
        calls = {
            str(k): {str(a): int(_int(n) or 0) for a, n in _mapping(v).items()}
            for k, v in _mapping(_need(doc, "calls")).items()
        }
        p = _mapping(_need(doc, "proactive"))
        return cls(
            calls=calls,
            recon_cpu_s=_float(doc.get("recon_cpu_s")) or 0.0,
            replan_cpu_s=_float(doc.get("replan_cpu_s")) or 0.0,
            supervisor_cpu_s=_float(doc.get("supervisor_cpu_s")) or 0.0,
            repair_wall_s=_float(doc.get("repair_wall_s")) or 0.0,
            via_replan=bool(doc.get("via_replan")),
            proactive=Proactive(
                _int(p.get("attempts")) or 0, _int(p.get("reconfigured")) or 0, _float(p.get("cpu_s")) or 0.0
            ),
            first_partial=_int(doc.get("first_partial")),
            end=_str(doc.get("end")),
            recon_budget_s=_float(doc.get("recon_budget_s")) or 0.0,
            replan_budget_s=_float(doc.get("replan_budget_s")) or 0.0,
        )


@dataclass(frozen=True, slots=True)
class ScalingStats:
    """§7.3/§7.4 (``scaling``, ``optimise``): the solver's figures and ReCon's answer beyond the columns."""

    #: ReCon's own figures (``ReconResult.stats``: model size, nodes, times), stored flat beside the rest.
    solver: Mapping[str, float | int]
    backend_used: str
    changed: int | None
    conflict: tuple[str, ...]
    detail: str
    budget_s: float

    OWN = ("backend_used", "changed", "conflict", "detail", "budget_s")

    def as_json(self) -> dict[str, object]:
        return {
            **self.solver,
            "backend_used": self.backend_used,
            "changed": self.changed,
            "conflict": list(self.conflict),
            "detail": self.detail,
            "budget_s": self.budget_s,
        }

    @classmethod
    def from_json(cls, doc: JsonObject) -> ScalingStats:
        solver: dict[str, float | int] = {}
        for k, v in doc.items():
            if k not in cls.OWN:
                number = _int(v) if isinstance(v, int) else _float(v)
                if number is None:
                    raise ValueError(f"'{k}' is not a number")
                solver[k] = number
        return cls(
            solver=solver,
            backend_used=str(_need(doc, "backend_used")),
            changed=_int(doc.get("changed")),
            conflict=tuple(str(c) for c in _list(doc.get("conflict", []))),
            detail=str(doc.get("detail") or ""),
            budget_s=_float(doc.get("budget_s")) or 0.0,
        )


@dataclass(frozen=True, slots=True)
class KernelAttempt:
    """One planning call of a kernel repair: towards kernel ``kernel`` (``None``: the goal)."""

    kernel: int | None
    status: str
    cpu_s: float


@dataclass(frozen=True, slots=True)
class KernelRepair:
    """What a §8.5 repair did, when one was needed."""

    patch_length: int
    kernel: int | None
    repair_wall_s: float
    attempts: tuple[KernelAttempt, ...]
    detail: str


@dataclass(frozen=True, slots=True)
class KernelStats:
    """§8.5 (``kernel-replanning``): the original plan, where it failed, the repair's status and length."""

    plan_s: float
    plan_cached: bool
    problem: int
    failed_at: int | None
    status: str
    repair_length: int | None
    repair: KernelRepair | None = None

    def as_json(self) -> dict[str, object]:
        doc: dict[str, object] = {
            "plan_s": self.plan_s,
            "plan_cached": self.plan_cached,
            "problem": self.problem,
            "failed_at": self.failed_at,
            "status": self.status,
            "repair_length": self.repair_length,
        }
        r = self.repair
        if r is not None:
            doc.update(
                patch_length=r.patch_length,
                kernel=r.kernel,
                repair_wall_s=r.repair_wall_s,
                attempts=[[a.kernel, a.status, a.cpu_s] for a in r.attempts],
                detail=r.detail,
            )
        return doc

    @classmethod
    def from_json(cls, doc: JsonObject) -> KernelStats:
        repair = None
        if "attempts" in doc:
            attempts = []
            for a in _list(doc["attempts"]):
                kernel, status, cpu_s = _list(a)
                attempts.append(KernelAttempt(_int(kernel), str(status), _float(cpu_s) or 0.0))
            repair = KernelRepair(
                _int(doc.get("patch_length")) or 0,
                _int(doc.get("kernel")),
                _float(doc.get("repair_wall_s")) or 0.0,
                tuple(attempts),
                str(doc.get("detail") or ""),
            )
        return cls(
            plan_s=_float(doc.get("plan_s")) or 0.0,
            plan_cached=bool(doc.get("plan_cached")),
            problem=_int(_need(doc, "problem")) or 0,
            failed_at=_int(doc.get("failed_at")),
            status=str(_need(doc, "status")),
            repair_length=_int(doc.get("repair_length")),
            repair=repair,
        )


@dataclass(frozen=True, slots=True)
class DriveResult:
    """One §9.6 drive: its mission, whether it completed, how far, how much of it slowed down."""

    mission: str
    length_m: float
    hazard: float
    completed: bool
    progress: float
    slowed: float
    violation: str | None
    duration_s: float
    switches: int


@dataclass(frozen=True, slots=True)
class ActsStats:
    """§9.6 (``acts``): every drive of the batch."""

    drives: tuple[DriveResult, ...]

    def as_json(self) -> dict[str, object]:
        return {"drives": [{f.name: getattr(d, f.name) for f in fields(d)} for d in self.drives]}

    @classmethod
    def from_json(cls, doc: JsonObject) -> ActsStats:
        drives = []
        for item in _list(_need(doc, "drives")):
            d = _mapping(item)
            drives.append(
                DriveResult(
                    mission=str(d["mission"]),
                    length_m=_float(d.get("length_m")) or 0.0,
                    hazard=_float(d.get("hazard")) or 0.0,
                    completed=bool(d.get("completed")),
                    progress=_float(d.get("progress")) or 0.0,
                    slowed=_float(d.get("slowed")) or 0.0,
                    violation=_str(d.get("violation")),
                    duration_s=_float(d.get("duration_s")) or 0.0,
                    switches=_int(d.get("switches")) or 0,
                )
            )
        return cls(tuple(drives))


@dataclass(frozen=True, slots=True)
class ReconScalingStats:
    """``bench/recon_scaling.py`` (``recon-scaling``): the case, ReCon's answer, wall seconds, nodes."""

    name: str
    answer: str
    seconds: float
    changed: int | None
    nodes: int

    def as_json(self) -> dict[str, object]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_json(cls, doc: JsonObject) -> ReconScalingStats:
        return cls(
            name=str(_need(doc, "name")),
            answer=str(_need(doc, "answer")),
            seconds=_float(doc.get("seconds")) or 0.0,
            changed=_int(doc.get("changed")),
            nodes=_int(doc.get("nodes")) or 0,
        )


@dataclass(frozen=True, slots=True)
class PlannerStats:
    """``bench/planner.py`` (``planner``): the planner's answer, its times, the plan and its replay.

    ``prediction`` (the predictor's status of the plan) only when a plan was found.
    """

    status: str
    time_s: float
    planner_time_s: float | None
    expanded: int | None
    detail: str
    length: int
    valid: bool | None
    failure: str
    plan: str
    prediction: str | None = None

    def as_json(self) -> dict[str, object]:
        doc: dict[str, object] = {f.name: getattr(self, f.name) for f in fields(self)}
        if self.prediction is None:
            del doc["prediction"]
        return doc

    @classmethod
    def from_json(cls, doc: JsonObject) -> PlannerStats:
        return cls(
            status=str(_need(doc, "status")),
            time_s=_float(_need(doc, "time_s")) or 0.0,
            planner_time_s=_float(doc.get("planner_time_s")),
            expanded=_int(doc.get("expanded")),
            detail=str(doc.get("detail") or ""),
            length=_int(doc.get("length")) or 0,
            valid=_bool(doc.get("valid")),
            failure=str(doc.get("failure") or ""),
            plan=str(doc.get("plan") or ""),
            prediction=_str(doc.get("prediction")),
        )


@dataclass(frozen=True, slots=True)
class ErrorStats:
    """An ``error`` row: the traceback; a planner job's also its status (``error``) and the exception's line."""

    traceback: str
    status: str | None = None
    detail: str | None = None

    def as_json(self) -> dict[str, object]:
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}

    @classmethod
    def from_json(cls, doc: JsonObject) -> ErrorStats:
        return cls(str(_need(doc, "traceback")), _str(doc.get("status")), _str(doc.get("detail")))


@dataclass(frozen=True, slots=True)
class OtherStats:
    """Stats of no known shape (a test's campaign, a cell another version wrote): the JSON as it is."""

    doc: JsonObject = field(default_factory=dict)

    def as_json(self) -> dict[str, object]:
        return dict(self.doc)

    @classmethod
    def from_json(cls, doc: JsonObject) -> OtherStats:
        return cls(dict(doc))


Stats = (
    CompetenceStats
    | ScalingStats
    | KernelStats
    | ActsStats
    | ReconScalingStats
    | PlannerStats
    | ErrorStats
    | OtherStats
)

#: Campaign → the type of its rows' stats (an ``error`` row's are :class:`ErrorStats`).
STATS_OF: Mapping[str, Callable[[JsonObject], Stats]] = {
    "competence": CompetenceStats.from_json,
    "competence-tight": CompetenceStats.from_json,
    "reserve": CompetenceStats.from_json,
    "scaling": ScalingStats.from_json,
    "optimise": ScalingStats.from_json,
    "kernel-replanning": KernelStats.from_json,
    "kernel-bench": KernelStats.from_json,  # bench/kernel_replanning.py (experiment/kernel_bench.py)
    "acts": ActsStats.from_json,
    "recon-scaling": ReconScalingStats.from_json,
    "planner": PlannerStats.from_json,
}


def stats_from_json(campaign: str, outcome: RowOutcome, doc: JsonObject) -> Stats:
    """The stats of a row of ``campaign`` from their JSON; :class:`OtherStats` when they have another shape."""
    read = (
        ErrorStats.from_json if outcome is RowOutcome.ERROR else STATS_OF.get(campaign, OtherStats.from_json)
    )
    try:
        return read(doc)
    except (KeyError, TypeError, ValueError):
        return OtherStats.from_json(doc)


# ---------------------------------------------------------------------------------------- the row


@dataclass(frozen=True, slots=True)
class RunRow:
    """One row of ``runs``: one case under one configuration, as a job (or the runner, for a killed job) made it."""

    campaign: str
    smoke: bool
    case_id: str
    config: str
    domain: str
    variant: str
    outcome: RowOutcome
    size: int | None = None
    seed: int | None = None
    noise_seed: int | None = None
    noise_level: float | None = None
    plan_length: int | None = None
    reason: str | None = None
    cpu_s: float | None = None
    wall_s: float | None = None
    repairs: int | None = None
    reconfigurations: int | None = None
    replans: int | None = None
    #: CPU seconds of each impasse's repair (§7.2).
    repair_cpu: tuple[float, ...] | None = None
    stability: float | None = None
    final_length: int | None = None
    optimal: bool | None = None
    objective: float | None = None
    variables: int | None = None
    constraints: int | None = None
    stats: Stats | None = None
    seed_info: SeedInfo | None = None
    #: When the row was stored (UTC, ISO 8601); ``None`` until then.
    finished_at: str | None = None

    @property
    def key(self) -> tuple[str, str]:
        return (self.case_id, self.config)

    @property
    def seconds(self) -> float | None:
        """The CPU time of the job's solving part, or its wall time when no CPU time was recorded."""
        return self.cpu_s if self.cpu_s is not None else self.wall_s

    def as_json(self) -> dict[str, object]:
        """The row as JSON: every column, ``stats`` and ``seed_info`` as objects, ``smoke``/``optimal`` as booleans."""
        doc: dict[str, object] = {f.name: getattr(self, f.name) for f in fields(self)}
        doc["outcome"] = self.outcome.value
        doc["repair_cpu"] = None if self.repair_cpu is None else list(self.repair_cpu)
        doc["stats"] = None if self.stats is None else self.stats.as_json()
        doc["seed_info"] = None if self.seed_info is None else dict(self.seed_info)
        return doc

    @classmethod
    def from_json(cls, doc: JsonObject) -> RunRow:
        """A row from :meth:`as_json` (a worker's line) or from the database's cells (JSON columns as text).

        Raises ``ValueError`` when an identifying column or the outcome is missing or of another kind.
        """
        outcome = RowOutcome(str(_need(doc, "outcome")))
        campaign = str(_need(doc, "campaign"))
        stats = _cell(doc.get("stats"))
        seed_info = _cell(doc.get("seed_info"))
        repair_cpu = _cell(doc.get("repair_cpu"))
        optimal = doc.get("optimal")
        return cls(
            campaign=campaign,
            smoke=bool(_need(doc, "smoke")),
            case_id=str(_need(doc, "case_id")),
            config=str(_need(doc, "config")),
            domain=str(doc.get("domain") or ""),
            variant=str(doc.get("variant") or ""),
            outcome=outcome,
            size=_int(doc.get("size")),
            seed=_int(doc.get("seed")),
            noise_seed=_int(doc.get("noise_seed")),
            noise_level=_float(doc.get("noise_level")),
            plan_length=_int(doc.get("plan_length")),
            reason=_str(doc.get("reason")),
            cpu_s=_float(doc.get("cpu_s")),
            wall_s=_float(doc.get("wall_s")),
            repairs=_int(doc.get("repairs")),
            reconfigurations=_int(doc.get("reconfigurations")),
            replans=_int(doc.get("replans")),
            repair_cpu=_floats(repair_cpu),
            stability=_float(doc.get("stability")),
            final_length=_int(doc.get("final_length")),
            optimal=None if optimal is None else bool(optimal),
            objective=_float(doc.get("objective")),
            variables=_int(doc.get("variables")),
            constraints=_int(doc.get("constraints")),
            stats=stats_from_json(campaign, outcome, stats) if isinstance(stats, Mapping) else None,
            seed_info=_seed_info(seed_info),
            finished_at=_str(doc.get("finished_at")),
        )


def _cell(value: object) -> object:
    """A JSON column's value: decoded when it is text (a database cell), ``None`` when that is not JSON."""
    if not isinstance(value, str):
        return value
    try:
        decoded: object = json.loads(value)
    except ValueError:
        return None
    return decoded


def _floats(value: object) -> tuple[float, ...] | None:
    if not isinstance(value, list):
        return None
    out = [_float(x) for x in value]
    return None if any(x is None for x in out) else tuple(x for x in out if x is not None)


def _seed_info(value: object) -> SeedInfo | None:
    if not isinstance(value, Mapping):
        return None
    return {str(k): v for k, v in value.items() if v is None or isinstance(v, str | int | float)}
