"""What one job does: run its case under its configuration and return its ``runs`` row.

One function per campaign, chosen by :data:`JOB_FUNCTIONS`; each takes a
:class:`~flexrr.experiment.cases.Job` and returns its row, a
:class:`~flexrr.experiment.row.RunRow` (the worker adds ``wall_s`` and turns
exceptions into ``error`` rows). Jobs run
in worker processes, never in the campaign's own process, so that a hard
limit can stop them.

* §7.2 ``competence`` — the case is executed in the noisy simulator under
  FLEX-RR, FLEX-R or FLEX-REPLAN (:class:`~flexrr.supervise.loop.Supervisor`);
  a *repair* is one impasse (the plan predicted not valid), whose CPU time
  is that of every ReCon and Replan call it took.
* §7.3 ``scaling`` / §7.4 ``optimise`` — one ReCon call from step 0.
* §8.5 ``kernel-replanning`` — kernel replanning vs replanning from scratch
  at the first step where fuel noise makes the plan not valid; the same
  cases (stations, noise, seeds) as ``bench/kernel_replanning.py``, whose
  campaign (:mod:`flexrr.experiment.kernel_bench`) adds ``kernel+``.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import replace

from flexrr.clock import fine_cpu
from flexrr.experiment.cases import Job, load_generated, scaling_generated
from flexrr.experiment.kernel_cases import (
    benchmarks_dir,
    checked_repair,
    execute_with_fuel_noise,
    kernel_task,
    original_plan,
    plan_key,
)
from flexrr.experiment.params import CompetenceParams, KernelParams, ScalingParams, SleepParams
from flexrr.experiment.row import (
    CompetenceStats,
    KernelStats,
    OtherStats,
    Proactive,
    RowOutcome,
    RunRow,
    ScalingStats,
)
from flexrr.experiment.slack import apply_bounds
from flexrr.generate import generate
from flexrr.supervise.loop import Supervisor
from flexrr.supervise.records import Outcome, Repair, RepairAnswer, RepairKind, StepRecord
from flexrr.task.plan import Plan
from flexrr.task.task import State

JobFunction = Callable[[Job], RunRow]


class TimedSupervisor(Supervisor):
    """The supervisor, with ``cpu_fine_s`` in every repair record, measured with :func:`~flexrr.clock.fine_cpu`."""

    def timed(self, record: Repair, cpu0: float) -> Repair:
        return self.amend(record, replace(record, cpu_fine_s=fine_cpu() - cpu0))

    def reconfigure(self, state: State, i: int) -> tuple[Plan | None, Repair]:
        cpu0 = fine_cpu()
        new, record = super().reconfigure(state, i)
        return new, self.timed(record, cpu0)

    def replan(self, state: State, i: int) -> tuple[Plan | None, Repair]:
        cpu0 = fine_cpu()
        new, record = super().replan(state, i)
        return new, self.timed(record, cpu0)

    def keep_reserve(self, state: State, i: int, trace: tuple[State, ...]) -> Repair | None:
        cpu0 = fine_cpu()
        record = super().keep_reserve(state, i, trace)
        return None if record is None else self.timed(record, cpu0)


# ---------------------------------------------------------------------------------------- §7.2


def competence_job(job: Job) -> RunRow:
    """Supervise the case's plan in the noisy simulator under the job's configuration (§7.2)."""
    from flexrr.supervise.environment import SimulatedEnvironment
    from flexrr.supervise.log import EventLog
    from flexrr.supervise.loop import RESERVE, Config
    from flexrr.supervise.noise import parse_noise

    assert job.size is not None and job.seed is not None
    params = job.params_as(CompetenceParams)
    generated = generate(job.domain, job.size, job.seed, hard=params.hard)
    task, plan = load_generated(apply_bounds(generated, dict(params.bounds)))
    impasses: list[tuple[Repair, ...]] = []
    proactive: list[Repair] = []

    def listen(event: Mapping[str, object]) -> None:
        if event.get("event") != "step":
            return
        step = StepRecord.from_json(event)
        if step.repairs:
            impasses.append(step.repairs)
        if step.reserve is not None:
            proactive.append(step.reserve)

    env = SimulatedEnvironment(task, parse_noise(params.noise), seed=job.noise_seed or 0)
    config = Config(
        mode=job.config,
        recon_budget_s=params.recon_budget_s or 1.0,
        replan_budget_s=params.replan_budget_s or None,
        reserve=RESERVE if params.reserve is None else params.reserve,
    )
    summary = TimedSupervisor(task, plan, env, config, EventLog(listener=listen)).run()
    repair_cpu = [sum(r.cpu_fine_s or 0.0 for r in records) for records in impasses]
    calls: dict[str, dict[str, int]] = {}
    for records in impasses:
        for r in records:
            kind = calls.setdefault(r.kind.value, {})
            kind[r.answer.value] = kind.get(r.answer.value, 0) + 1
    success = summary.outcome is Outcome.SUCCESS
    recon_cpu = sum(r.cpu_fine_s or 0.0 for rs in impasses for r in rs if r.kind is RepairKind.RECONFIGURE)
    total_cpu = sum(repair_cpu)
    stats = CompetenceStats(
        calls=calls,
        recon_cpu_s=recon_cpu,
        replan_cpu_s=total_cpu - recon_cpu,
        supervisor_cpu_s=summary.repair_cpu_s,
        repair_wall_s=summary.repair_wall_s,
        via_replan=summary.replans + summary.kernel_replans > 0,
        proactive=Proactive(
            len(proactive),
            sum(r.answer is RepairAnswer.RECONFIGURED for r in proactive),
            sum(r.cpu_fine_s or 0.0 for r in proactive),
        ),
        first_partial=params.first_partial,
        end=summary.reason,
        recon_budget_s=params.recon_budget_s,
        replan_budget_s=params.replan_budget_s,
    )
    return replace(
        job.row(RowOutcome(summary.outcome.value), None if success else summary.reason),
        cpu_s=total_cpu,
        repairs=len(impasses),
        reconfigurations=summary.reconfigurations,
        replans=summary.replans + summary.kernel_replans,
        repair_cpu=tuple(repair_cpu),
        stability=summary.stability if success else None,
        final_length=summary.steps,
        stats=stats,
        seed_info={
            "generator_seed": job.seed,
            "noise_seed": job.noise_seed,
            "noise": params.noise,
            "pythonhashseed": os.environ.get("PYTHONHASHSEED"),
        },
    )


# ---------------------------------------------------------------------------------------- §7.3 / §7.4


def scaling_job(job: Job) -> RunRow:
    """One ReCon call from step 0 (§7.3), minimising the job's objective when it has one (§7.4)."""
    from flexrr.lang.model import FluentTerm
    from flexrr.recon.dmap import Dmap
    from flexrr.recon.reconfigure import reconfigure
    from flexrr.recon.result import Answer
    from flexrr.task.ground import compile_expression

    params = job.params_as(ScalingParams)
    task, plan = load_generated(scaling_generated(job))
    objective = None
    if params.objective:
        name = params.objective
        objective = ("minimize", compile_expression(task, FluentTerm(name, ())), f"({name})")
    dmap = Dmap(task, plan)  # the plan's model, built once per plan (Alg. 3); the call solves its DMAP
    cpu0 = fine_cpu()
    result = reconfigure(
        task,
        plan,
        0,
        task.init,
        backend=params.backend,
        timeout_s=params.budget_s,
        objective=objective,
        dmap=dmap,
    )
    cpu = fine_cpu() - cpu0
    stats = dict(result.stats)
    outcomes = {
        Answer.RECONFIGURED: RowOutcome.RECONFIGURED,
        Answer.INFEASIBLE: RowOutcome.INFEASIBLE,
        Answer.ALREADY_VALID: RowOutcome.ALREADY_VALID,
        Answer.TIMEOUT: RowOutcome.TIMEOUT,
    }
    outcome = outcomes.get(result.status, RowOutcome.ERROR)
    reason = None
    if outcome is RowOutcome.ERROR:
        reason = f"ReCon answered {result.status.value}: {result.detail}"
    elif outcome is RowOutcome.TIMEOUT:
        reason = f"no answer within {params.budget_s:g} s"
    elif objective is not None and outcome is RowOutcome.RECONFIGURED and not result.optimal:
        reason = "best found within the budget, optimality not proven"
    return replace(
        job.row(outcome, reason),
        cpu_s=cpu,
        optimal=None if objective is None else bool(result.optimal),
        objective=result.objective_value if objective is not None else None,
        variables=int(stats.get("modality_variables", 0)) + int(stats.get("numeric_variables", 0)),
        constraints=int(stats.get("constraints", 0)),
        stats=ScalingStats(
            solver=stats,
            backend_used=result.backend,
            changed=result.changed,
            conflict=tuple(result.conflict),
            detail=result.detail,
            budget_s=params.budget_s,
        ),
        seed_info={"generator_seed": job.seed, "pythonhashseed": os.environ.get("PYTHONHASHSEED")},
    )


# ---------------------------------------------------------------------------------------- §8.5


def kernel_job(job: Job) -> RunRow:
    """Kernel replanning (``kernel``, ``kernel+``) or replanning from scratch (``scratch``) at the first failure (§8.5)."""
    from flexrr.kernel.regress import compute_kernels
    from flexrr.kernel.replan import RepairStatus, ReplanOptions, bounded, kernel_replan, replan_from_scratch

    params = job.params_as(KernelParams)
    problem = params.problem
    level = float(job.noise_level or 0.0)
    task, text = kernel_task(job.variant, problem, benchmarks_dir(params.benchmarks))
    plan, plan_s, cached = original_plan(task, plan_key(job.variant, problem, text), params.plan_budget_s)
    kernels = compute_kernels(task, plan)
    noise_seed = f"{job.variant}-{problem}-{level}"
    found = execute_with_fuel_noise(task, plan, kernels, level, noise_seed)
    row = replace(job.row(RowOutcome.SOLVED), plan_length=len(plan))
    seed_info = {
        "noise_seed": noise_seed,
        "noise": f"flights burn level × U(0.5, 1.5) more fuel, level {level:g}",
        "pythonhashseed": os.environ.get("PYTHONHASHSEED"),
    }
    if found is None:
        return replace(
            row,
            reason="nothing to repair: the plan stayed valid under the noise",
            cpu_s=0.0,
            final_length=len(plan),
            stats=KernelStats(plan_s, cached, problem, None, "already-valid", len(plan)),
            seed_info=seed_info,
        )
    step, state = found
    if job.config in ("kernel", "kernel+"):
        options = ReplanOptions(timeout_s=params.patch_budget_s, scratch_timeout_s=params.scratch_budget_s)
        result = kernel_replan(
            task, plan, step, state, kernels, options if job.config == "kernel" else bounded(options)
        )
    else:
        result = replan_from_scratch(task, state, timeout_s=params.scratch_budget_s)
    solved = result.status in (RepairStatus.PATCHED, RepairStatus.REPLANNED, RepairStatus.ALREADY_VALID)
    repair = checked_repair(task, state, result, job.config, solved)
    return replace(
        row,
        outcome=RowOutcome.SOLVED if solved else RowOutcome.UNSOLVED,
        reason=None if solved else result.detail,
        cpu_s=result.cpu_s,
        final_length=step + len(result.plan) if solved else None,
        stats=KernelStats(
            plan_s,
            cached,
            problem,
            step,
            result.status.value,
            len(result.plan) if solved else None,
            repair,
        ),
        seed_info=seed_info,
    )


# ---------------------------------------------------------------------------------------- tests


def sleep_job(job: Job) -> RunRow:
    """For tests of the runner: sleep ``params.seconds`` (a stuck solver), then succeed."""
    time.sleep(job.params.seconds if isinstance(job.params, SleepParams) else 0.0)
    return replace(job.row(RowOutcome.SUCCESS), stats=OtherStats({"pid": os.getpid()}))


#: Campaign → job function (``sleep`` is for tests of the runner).
JOB_FUNCTIONS: dict[str, JobFunction] = {
    "competence": competence_job,
    "competence-tight": competence_job,
    "scaling": scaling_job,
    "optimise": scaling_job,
    "kernel-replanning": kernel_job,
    "acts": lambda job: _acts_job(job),
    "planner": lambda job: _planner_job(job),
    "recon-scaling": lambda job: _scaling_bench_job(job),
    "kernel-bench": lambda job: _kernel_bench_job(
        job
    ),  # bench/kernel_replanning.py: kernel, kernel+, scratch
    "reserve": competence_job,  # bench/reserve.py: FLEX-RR at several reserve sizes
}


def _scaling_bench_job(job: Job) -> RunRow:
    from flexrr.experiment.scaling_bench import scaling_bench_job

    return scaling_bench_job(job)


def _kernel_bench_job(job: Job) -> RunRow:
    from flexrr.experiment.kernel_bench import kernel_bench_job

    return kernel_bench_job(job)


def _planner_job(job: Job) -> RunRow:
    from flexrr.experiment.planner_bench import planner_job

    return planner_job(job)


def _acts_job(job: Job) -> RunRow:
    from flexrr.experiment.acts import acts_job

    return acts_job(job)


def run_job(job: Job) -> RunRow:
    """The row of ``job`` (without ``wall_s``); exceptions propagate to the worker."""
    if job.config == "sleep" or isinstance(job.params, SleepParams):
        return sleep_job(job)
    try:
        function = JOB_FUNCTIONS[job.campaign]
    except KeyError:
        raise ValueError(f"unknown campaign '{job.campaign}'") from None
    return function(job)


def encode(job: Job) -> str:
    return json.dumps(job.as_json(), sort_keys=True)
