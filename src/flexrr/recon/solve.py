"""ReCon's solving stage: a DMAP instance, a request and a backend give a re-checked result.

No classification and no policy here: :func:`solve` asks the backend once,
turns its assignment into a plan and has the simulator check it (SPEC §3:
every repaired plan is re-checked) against the goals of the
:class:`Problem` — the task's, or goals tightened by a reserve
(:mod:`flexrr.recon.policy`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from flexrr.clock import Stopwatch
from flexrr.recon.backends import Backend
from flexrr.recon.dmap import DmapInstance
from flexrr.recon.explain import step_conflict
from flexrr.recon.result import Answer, BackendAnswer, ReconResult, Request
from flexrr.simulate.predict import Prediction, predict
from flexrr.task.plan import Plan, Step, with_modality
from flexrr.task.task import State, Task


@dataclass(frozen=True, slots=True)
class Problem:
    """The DMAP of ``plan`` from ``state`` as ``instance``; ``goals`` is ``task`` or it with tightened goals."""

    task: Task
    goals: Task
    plan: Plan
    state: State
    instance: DmapInstance

    @property
    def step(self) -> int:
        return self.instance.start

    def check(self, plan: Plan) -> tuple[Prediction, bool]:
        """The simulator's prediction of ``plan`` on the task, and whether it meets :attr:`goals` too.

        The tightened goals imply the task's, so one prediction decides both;
        it keeps its trace, for the caller's reserve (:func:`~flexrr.recon.policy.reserve_level`).
        """
        prediction = predict(self.task, plan, self.state, self.step, trace=True)
        return prediction, prediction.valid and meets(self.goals, prediction)


def meets(goals: Task, prediction: Prediction) -> bool:
    """A valid prediction whose final state meets the numeric goals of ``goals`` (same task, other goals)."""
    values, tol = prediction.final_state.values, goals.tolerance
    return prediction.valid and all(c.holds(values, tol) for c in goals.goal.numeric)


def solve_instance(instance: DmapInstance, request: Request, backend: Backend) -> tuple[BackendAnswer, str]:
    """The backend's answer and the name of the backend that gave it."""
    answer = backend.solve(instance, request)
    return answer, answer.solver or backend.name


def apply_assignment(plan: Plan, instance: DmapInstance, assignment: tuple[int, ...]) -> Plan:
    """The plan with steps ``instance.start..`` in the modalities of ``assignment``."""
    steps: list[Step] = list(plan[: instance.start])
    for offset, j in enumerate(assignment):
        step = plan[instance.start + offset]
        steps.append(with_modality(step, instance.choices[offset][j].name))
    return tuple(steps)


def changes(plan: Plan, new_plan: Plan, step: int) -> int:
    """How many steps from ``step`` on have another modality in ``new_plan``."""
    return sum(
        1 for a, b in zip(plan[step:], new_plan[step:], strict=True) if a.modality.name != b.modality.name
    )


@dataclass(frozen=True, slots=True)
class Solved:
    """:func:`solve`'s result, with the backend's raw answer (what a tie-break starts from)."""

    result: ReconResult
    answer: BackendAnswer


def solve(problem: Problem, request: Request, backend: Backend, clock: Stopwatch) -> Solved:
    """Ask ``backend`` once, then re-check its plan; ``clock`` runs since the reconfiguration began."""
    instance = problem.instance
    solve0 = time.perf_counter()
    answer, used = solve_instance(instance, request, backend)
    solve_s = time.perf_counter() - solve0
    stats: dict[str, float | int] = {
        **instance.stats.as_json(),
        "solve_s": solve_s,
        "wall_s": clock.wall(),
        "cpu_s": clock.cpu(),
        "nodes": answer.nodes,
    }
    if answer.status is not Answer.RECONFIGURED or answer.assignment is None:
        conflict = answer.conflict
        if answer.status is Answer.INFEASIBLE and all(c.startswith("goal:") for c in conflict):
            conflict = step_conflict(instance) or conflict  # name the step that fails first, as smt does
        failed = ReconResult(answer.status, None, used, conflict=conflict, detail=answer.detail, stats=stats)
        return Solved(failed, answer)
    new_plan = apply_assignment(problem.plan, instance, answer.assignment)
    prediction, ok = problem.check(new_plan)
    if not ok:
        failure = prediction.failure.describe() if prediction.failure else "a tightened goal fails"
        detail = f"backend {used} answered a plan the simulator rejects: {failure}"
        return Solved(ReconResult(Answer.UNSUPPORTED, None, used, detail=detail, stats=stats), answer)
    result = ReconResult(
        Answer.RECONFIGURED,
        new_plan,
        used,
        changed=changes(problem.plan, new_plan, problem.step),
        optimal=answer.optimal,
        objective_value=answer.objective_value,
        detail=answer.detail,
        stats=stats,
        prediction=prediction,
    )
    return Solved(result, answer)
