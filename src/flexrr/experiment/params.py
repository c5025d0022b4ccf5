"""What a job needs beyond its columns, per campaign: one frozen dataclass each, :data:`JobParams` their union.

A :class:`~flexrr.experiment.job.Job` carries one of them as ``params``; the
job functions read it by attribute (:meth:`Job.params_as
<flexrr.experiment.job.Job.params_as>` narrows it). JSON only at the
worker's pipe: :func:`params_json` writes the fields with the class's
``kind`` (``{"kind": "kernel", "problem": 14, ...}``) and
:func:`params_from_json` reads them back, refusing an unknown kind, an
unknown key or a value of the wrong type. (Params are not stored in the
results database: rows are.)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields
from typing import Any, ClassVar

JsonObject = Mapping[str, object]

#: A §7.2 case's goal bounds: (goal index, its right-hand side), by index.
Bounds = tuple[tuple[int, float], ...]


@dataclass(frozen=True, slots=True)
class CompetenceParams:
    """§7.2 (``competence``, ``competence-tight``, ``reserve``): the noise, the budgets and the case's bounds.

    ``reserve`` is the ``reserve`` campaign's (``bench/reserve.py``); ``None``
    keeps the supervisor's default.
    """

    kind: ClassVar[str] = "competence"
    noise: str
    recon_budget_s: float
    replan_budget_s: float
    hard: bool = False
    first_partial: int | None = None
    bounds: Bounds = ()
    suite: str = "slack"
    reserve: float | None = None


@dataclass(frozen=True, slots=True)
class ScalingParams:
    """§7.3 / §7.4 (``scaling``, ``optimise``): the backend, the budget, the objective fluent (§7.4 only)."""

    kind: ClassVar[str] = "scaling"
    backend: str
    budget_s: float
    objective: str | None = None


@dataclass(frozen=True, slots=True)
class ReconScalingParams:
    """``bench/recon_scaling.py`` (``recon-scaling``): the budget of the one ReCon call, §7.4 or not."""

    kind: ClassVar[str] = "recon-scaling"
    timeout: float
    optimise: bool


@dataclass(frozen=True, slots=True)
class KernelParams:
    """§8.5 (``kernel-replanning``): the problem, the benchmarks folder (None: shipped) and the budgets."""

    kind: ClassVar[str] = "kernel"
    problem: int
    patch_budget_s: float
    scratch_budget_s: float
    plan_budget_s: float
    benchmarks: str | None = None


@dataclass(frozen=True, slots=True)
class KernelBenchParams:
    """``bench/kernel_replanning.py`` (``kernel-bench``): the problem and the benchmarks folder (None: shipped)."""

    kind: ClassVar[str] = "kernel-bench"
    problem: int
    benchmarks: str | None = None


@dataclass(frozen=True, slots=True)
class PlannerParams:
    """``bench/planner.py`` (``planner``): the problem's name and texts and its budget."""

    kind: ClassVar[str] = "planner"
    problem: str
    budget: float
    domain_text: str
    problem_text: str


@dataclass(frozen=True, slots=True)
class ActsParams:
    """§9.6 (``acts``): how many drives of the job's class the batch runs."""

    kind: ClassVar[str] = "acts"
    drives: int


@dataclass(frozen=True, slots=True)
class SleepParams:
    """For tests of the runner: the job sleeps ``seconds`` (a stuck solver), then succeeds."""

    kind: ClassVar[str] = "sleep"
    seconds: float = 0.0


JobParams = (
    CompetenceParams
    | ScalingParams
    | ReconScalingParams
    | KernelParams
    | KernelBenchParams
    | PlannerParams
    | ActsParams
    | SleepParams
)

_CLASSES: tuple[type[JobParams], ...] = (
    CompetenceParams,
    ScalingParams,
    ReconScalingParams,
    KernelParams,
    KernelBenchParams,
    PlannerParams,
    ActsParams,
    SleepParams,
)

#: ``kind`` → its class.
PARAMS_OF: Mapping[str, type[JobParams]] = {c.kind: c for c in _CLASSES}


def params_json(params: JobParams) -> dict[str, object]:
    """``params`` as JSON: ``kind`` and every field (bounds as ``{"<goal index>": bound}``)."""
    doc: dict[str, object] = {"kind": params.kind}
    for f in fields(params):
        value = getattr(params, f.name)
        doc[f.name] = {str(i): b for i, b in value} if f.type == "Bounds" else value
    return doc


def params_from_json(doc: JsonObject) -> JobParams:
    """The params :func:`params_json` wrote; ValueError naming the key for anything else."""
    kind = doc.get("kind")
    cls = PARAMS_OF.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise ValueError(f"params: unknown kind {kind!r} (known: {', '.join(PARAMS_OF)})")
    known = {f.name: f for f in fields(cls)}
    extra = sorted(set(doc) - set(known) - {"kind"})
    if extra:
        raise ValueError(f"params of kind '{kind}': unknown key(s) {', '.join(extra)}")
    values: dict[str, Any] = {}
    for name, f in known.items():
        if name in doc:
            values[name] = _value(f"{kind}.{name}", str(f.type), doc[name])
        elif f.default is MISSING:
            raise ValueError(f"params of kind '{kind}': no '{name}'")
    return cls(**values)


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _value(where: str, annotation: str, value: object) -> object:
    """``value`` read as a field of type ``annotation``; ValueError when it is not one."""
    base = annotation.removesuffix(" | None")
    if value is None and base != annotation:
        return None
    fits = {
        "float": _number(value),
        "int": isinstance(value, int) and not isinstance(value, bool),
        "str": isinstance(value, str),
        "bool": isinstance(value, bool),
    }
    if fits.get(base):
        return float(value) if base == "float" and isinstance(value, int | float) else value
    bounds = _bounds(value) if base == "Bounds" else None
    if bounds is not None:
        return bounds
    raise ValueError(f"params {where}: not a {annotation}: {value!r}")


def _bounds(value: object) -> Bounds | None:
    """``{"<goal index>": bound}`` as bounds, by index (None: not that)."""
    if not isinstance(value, Mapping):
        return None
    out = []
    for i, b in value.items():
        if not (
            isinstance(i, str) and i.isdigit() and isinstance(b, int | float) and not isinstance(b, bool)
        ):
            return None
        out.append((int(i), float(b)))
    return tuple(sorted(out))
