"""The §8.5 cases' material: the IPC-2002 ZenoTravel tasks (normal and hard), their original plans, the fuel noise.

Shared by the thesis' kernel-replanning campaign (:func:`flexrr.experiment.jobs.kernel_job`) and the
kernel-bench campaign (:mod:`flexrr.experiment.kernel_bench`), which both import it.
"""

from __future__ import annotations

import hashlib
import os
import random
import re
import time
from pathlib import Path
from typing import Any

from flexrr import benchmarks as shipped_benchmarks
from flexrr.experiment.cases import cache_dir
from flexrr.experiment.row import KernelAttempt, KernelRepair


def benchmarks_dir(given: str | None = None) -> Path:
    """The IPC benchmarks: the job's ``benchmarks`` folder when it names one, else those shipped with flexrr."""
    return Path(given) if given else shipped_benchmarks.root()


def hard_zenotravel_domain() -> Path:
    """§8.5's hard ZenoTravel (refuel only at a station), shipped in ``flexrr/benchmarks``."""
    return shipped_benchmarks.zenotravel_hard_domain()


def with_stations(text: str) -> str:
    """The problem with ``(station c)`` for every even-numbered city and every aircraft's starting city."""
    cities = sorted(set(re.findall(r"\b(city\d+)\s*-\s*city", text)), key=lambda c: int(c[4:]))
    init = text.split("(:goal")[0]
    starts = set(re.findall(r"\(at\s+plane\d+\s+(city\d+)\)", init))
    stations = [c for c in cities if int(c[4:]) % 2 == 0 or c in starts]
    return text.replace("(:init", "(:init " + " ".join(f"(station {c})" for c in stations), 1)


def kernel_task(variant: str, problem: int, benchmarks: Path) -> tuple[Any, str]:
    """The grounded IPC-2002 ZenoTravel problem ``problem`` in the normal or hard domain, and its text."""
    from flexrr.lang.load import load_domain, problem_from_text
    from flexrr.task.ground import ground

    folder = benchmarks / "zenotravel-numeric"
    text = (folder / f"p{problem:02d}.pddl").read_text(encoding="utf-8")
    if variant == "hard":
        domain = load_domain(str(hard_zenotravel_domain()))
        text = with_stations(text)
    else:
        domain = load_domain(str(folder / "domain.pddl"))
    return ground(domain, problem_from_text(text, domain, f"{variant}-p{problem:02d}.pddl")), text


def original_plan(task: Any, key: str, budget_s: float) -> tuple[Any, float, bool]:
    """The plan of the case found by the built-in planner (cached by problem text): (plan, seconds, cached)."""
    from flexrr.lang.planfile import parse_plan_text
    from flexrr.plan.planner import PlanStatus, plan
    from flexrr.simulate.predict import Status, predict
    from flexrr.task.plan import bind_plan, plan_text

    folder = cache_dir()
    path = None if folder is None else folder / "plans" / f"{key}.plan"
    if path is not None and path.is_file():
        try:
            found = bind_plan(task, parse_plan_text(path.read_text(encoding="utf-8"), str(path)), str(path))
            if predict(task, found).status is Status.VALID:
                return found, 0.0, True
        except Exception:  # a stale or broken cache entry: plan again
            pass
    t0 = time.process_time()
    result = plan(task, timeout_s=budget_s)
    seconds = time.process_time() - t0
    if result.status is not PlanStatus.SOLVED or predict(task, result.plan).status is not Status.VALID:
        raise RuntimeError(f"no valid original plan ({result.status.value} after {seconds:.1f} s)")
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".tmp{os.getpid()}")
            tmp.write_text(plan_text(result.plan), encoding="utf-8")
            tmp.replace(path)
        except OSError:
            pass
    return result.plan, seconds, False


def execute_with_fuel_noise(task: Any, plan: Any, kernels: Any, level: float, seed: str) -> Any:
    """Run the plan with extra fuel burnt by every flight until the kernels say it is not valid (§8.5).

    Every flight burns ``level × u`` more fuel than modelled (``u`` uniform
    in [0.5, 1.5], drawn from ``seed``; never below an empty tank). Returns
    (step, observed state) at the first step not valid, or ``None``.
    """
    from flexrr.kernel.monitor import classify
    from flexrr.simulate.apply import apply
    from flexrr.simulate.predict import Status
    from flexrr.task.task import State

    rng = random.Random(seed)
    used = task.fluent_ids["(total-fuel-used)"]
    state = task.init
    for i, step in enumerate(plan):
        if classify(kernels, state, i) is not Status.VALID:
            return i, state
        after = apply(state, step.action, step.modality)
        if step.action.schema in ("fly", "zoom"):
            values = list(after.values)
            for e in step.modality.effects:
                if e.op == "decrease" and task.fluents[e.target].startswith("(fuel "):
                    extra = (state.values[e.target] - after.values[e.target]) * level * rng.uniform(0.5, 1.5)
                    extra = min(extra, max(0.0, after.values[e.target]))
                    values[e.target] -= extra
                    values[used] += extra
            after = State(after.atoms, tuple(values))
        state = after
    if classify(kernels, state, len(plan)) is not Status.VALID:
        return len(plan), state
    return None


def plan_key(variant: str, problem: int, text: str) -> str:
    """The name of the case's cached original plan: the domain variant, the problem and its text's hash."""
    return f"zeno-{variant}-p{problem:02d}-" + hashlib.sha256(text.encode()).hexdigest()[:12]


def checked_repair(task: Any, state: Any, result: Any, config: str, solved: bool) -> KernelRepair:
    """The stored record of a repair ``result`` (kernel or scratch), its plan replayed by the predictor if ``solved``."""
    from flexrr.simulate.predict import Status, predict

    if solved and predict(task, result.plan, state).status is not Status.VALID:
        raise RuntimeError(f"{config}: the repaired plan fails the predictor's check")
    attempts = tuple(KernelAttempt(a.kernel, a.status, a.cpu_s) for a in result.attempts)
    return KernelRepair(len(result.patch), result.kernel, result.wall_s, attempts, result.detail)
