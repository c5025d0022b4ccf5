"""What a campaign runs: a :class:`Job` (one case × configuration) and the :class:`Selection` it is built from.

Apart from :mod:`flexrr.experiment.cases` (which re-exports both) so that the campaigns' own modules
(:mod:`flexrr.experiment.acts`, ...) can build jobs without importing the module that dispatches to them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

from flexrr.experiment.params import JobParams, params_from_json, params_json
from flexrr.experiment.row import RowOutcome, RunRow

P = TypeVar("P", bound=JobParams)

#: Extra budget factor of ``--smoke`` (on top of ``--budget-scale``).
SMOKE_SCALE = 0.05


@dataclass(frozen=True, slots=True)
class Job:
    """One (case, configuration) of a campaign: what to run, with which seeds, budgets and hard limit.

    ``params`` holds the budgets and whatever the job function needs beyond
    the generator arguments (noise specification, bounds, backend, …), one
    :mod:`~flexrr.experiment.params` class per campaign (keyword only);
    ``limit_s`` is the wall time after which the job is killed.
    """

    campaign: str
    smoke: bool
    case_id: str
    config: str
    domain: str
    variant: str
    limit_s: float
    size: int | None = None
    seed: int | None = None
    noise_seed: int | None = None
    noise_level: float | None = None
    plan_length: int | None = None
    params: JobParams = field(kw_only=True)

    @property
    def key(self) -> tuple[str, str]:
        return (self.case_id, self.config)

    def params_as(self, kind: type[P]) -> P:
        """``params``, which must be of class ``kind`` (TypeError naming the job otherwise)."""
        if not isinstance(self.params, kind):
            raise TypeError(
                f"job {self.case_id} / {self.config} of campaign '{self.campaign}': "
                f"params are {type(self.params).__name__}, not {kind.__name__}"
            )
        return self.params

    def as_json(self) -> dict[str, Any]:
        doc: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)}
        doc["params"] = params_json(self.params)
        return doc

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> Job:
        return cls(**{**doc, "params": params_from_json(doc["params"])})

    def row(self, outcome: RowOutcome, reason: str | None = None) -> RunRow:
        """The row of this job with ``outcome``: the columns every row of it has (the job adds the rest)."""
        return RunRow(
            campaign=self.campaign,
            smoke=self.smoke,
            case_id=self.case_id,
            config=self.config,
            domain=self.domain,
            variant=self.variant,
            outcome=outcome,
            size=self.size,
            seed=self.seed,
            noise_seed=self.noise_seed,
            noise_level=self.noise_level,
            plan_length=self.plan_length,
            reason=reason,
        )


@dataclass(frozen=True, slots=True)
class Selection:
    """What part of a campaign to build: smoke or full, which domains, at most how many cases each."""

    smoke: bool = False
    domains: tuple[str, ...] | None = None
    limit: int | None = None
    budget_scale: float = 1.0
    suite: str = "slack"  # the §7.2 suite (SUITES); other campaigns have one
    benchmarks: str | None = None  # kernel-replanning: a folder with zenotravel-numeric/ (None: shipped)

    @property
    def scale(self) -> float:
        """The factor applied to the thesis' budgets."""
        return self.budget_scale * (SMOKE_SCALE if self.smoke else 1.0)
