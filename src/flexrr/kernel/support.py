"""What the FLEX-RR supervisor uses from the kernels: monitoring (Def. 17) and kernel replanning (§8.4.3).

Kernels are computed once per plan, updated incrementally after a
reconfiguration (same actions, new modalities: only the numeric part is
regressed again) and recomputed after a replan.
"""

from __future__ import annotations

from typing import Any

from flexrr.kernel.kernel import KernelSet
from flexrr.kernel.monitor import classify
from flexrr.kernel.regress import compute_kernels, reconfigured
from flexrr.kernel.replan import RepairStatus, ReplanOptions, kernel_replan
from flexrr.simulate.predict import Prediction, Status, predict
from flexrr.task.plan import Plan
from flexrr.task.task import State, Task


class SupervisorSupport:
    def __init__(self) -> None:
        self._plan: Plan | None = None
        self._task: Task | None = None
        self._kernels: KernelSet | None = None

    def kernels(self, task: Task, plan: Plan) -> KernelSet:
        if self._kernels is not None and self._plan is plan and self._task is task:
            return self._kernels
        same_actions = (
            self._kernels is not None
            and self._task is task
            and self._plan is not None
            and [s.action for s in self._plan] == [s.action for s in plan]
        )
        if same_actions:
            assert self._kernels is not None
            kernels = reconfigured(self._kernels, plan)
        else:
            kernels = compute_kernels(task, plan)
        self._plan, self._task, self._kernels = plan, task, kernels
        return kernels

    def monitor(self, task: Task, plan: Plan, state: State, step: int) -> Prediction:
        """Def. 17: the status from Sⁱ and Kⁱ alone; simulation only to explain a plan that is not valid."""
        status = classify(self.kernels(task, plan), state, step)
        if status is Status.VALID:
            return Prediction(Status.VALID, None, state, None, step)
        explained = predict(task, plan, state, step)
        assert explained.status is status, "kernel monitoring disagrees with the predictor"
        return explained

    def replan(self, task: Task, plan: Plan, state: State, step: int, config: Any) -> Plan | None:
        """A patch to the kernel Kⁱ (or a later one) followed by the old suffix, shortened by its kernels.

        None when no patch is found (the supervisor then replans from scratch).
        """
        result = kernel_replan(
            task,
            plan,
            step,
            state,
            self.kernels(task, plan),
            ReplanOptions(
                timeout_s=min(10.0, float(config.replan_budget)),
                scratch_timeout_s=0.0,
                lookahead=2,
                shortcut_window=8,
            ),
        )
        if result.status is not RepairStatus.PATCHED:
            return None
        return plan[:step] + result.plan
