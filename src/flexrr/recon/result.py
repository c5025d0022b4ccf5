"""What a reconfiguration returns: answers with a status enum, never ``None`` for "did not work"."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING

from flexrr.deadline import Deadline
from flexrr.simulate.predict import Prediction
from flexrr.task import expr as x
from flexrr.task.plan import Plan

if TYPE_CHECKING:
    from flexrr.recon.dmap import DmapInstance


class Answer(Enum):
    RECONFIGURED = "reconfigured"
    INFEASIBLE = "infeasible"
    TIMEOUT = "timeout"
    ALREADY_VALID = "already-valid"
    INVALID = "invalid"  # the plan is propositionally broken: only replanning can help
    UNSUPPORTED = "unsupported"  # the backend cannot encode this instance (e.g. non-linear for MILP)


@dataclass(frozen=True, slots=True)
class Objective:
    """Minimise or maximise an expression over the last layer (§7.4).

    The caller states it over the task's fluents; :func:`flexrr.recon.policy.objective_over`
    restates it over an instance's variables, which is what a backend reads.
    """

    direction: str  # "minimize" | "maximize"
    expr: x.NumExpr
    text: str

    def __post_init__(self) -> None:
        if self.direction not in ("minimize", "maximize"):
            raise ValueError(f"direction must be minimize or maximize, not {self.direction!r}")


@dataclass(frozen=True, slots=True)
class Request:
    """What a backend is asked: by ``deadline``, any / fewest-changes / optimal assignment.

    ``start`` is an assignment known to be valid (choice indices per remaining
    step), which a backend may start from (a MILP start, a first incumbent).
    ``max_changes`` bounds the number of changed modalities (only the MILP
    backend reads it: the slack tie-break of :func:`~flexrr.recon.reconfigure.reconfigure`).
    """

    deadline: Deadline = field(default_factory=lambda: Deadline.after(30.0))
    minimal_change: bool = True
    objective: Objective | None = None
    start: tuple[int, ...] | None = None
    max_changes: int | None = None


@dataclass(frozen=True, slots=True)
class BackendAnswer:
    """A backend's raw answer: choice indices per remaining step, or why there are none."""

    status: Answer
    assignment: tuple[int, ...] | None = None
    optimal: bool | None = None
    objective_value: float | None = None
    conflict: tuple[str, ...] = ()
    nodes: int = 0
    detail: str = ""
    #: The backend that answered when it is not the one asked (the winner of a portfolio).
    solver: str = ""


@dataclass(frozen=True, slots=True)
class ReconResult:
    """The answer of :func:`~flexrr.recon.reconfigure.reconfigure`.

    For ``RECONFIGURED`` the plan has the new modalities and has been re-checked
    by the predictor; ``changed`` counts the steps whose modality changed.
    ``optimal`` says whether the requested optimum (fewest changes, or the
    objective) was proven, ``None`` when none was asked. ``conflict`` names the
    goal and precondition constraints an infeasibility proof rests on, where
    the backend can tell.
    """

    status: Answer
    plan: Plan | None
    backend: str
    changed: int | None = None
    optimal: bool | None = None
    objective_value: float | None = None
    conflict: tuple[str, ...] = ()
    detail: str = ""
    stats: dict[str, float | int] = field(default_factory=dict)
    #: The simulator's prediction of ``plan`` from the step asked, when ReCon made one (callers reuse it).
    prediction: Prediction | None = field(default=None, compare=False, repr=False)


def proven_by_invariants(instance: DmapInstance) -> BackendAnswer | None:
    """The answer every backend gives at once to an instance the invariant analysis proved infeasible, else None."""
    if instance.infeasible is None:
        return None
    return BackendAnswer(Answer.INFEASIBLE, conflict=(instance.infeasible,), detail="invariant analysis")
