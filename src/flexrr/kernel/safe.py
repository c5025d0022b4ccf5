"""Safe execution modalities (Def. 18, Alg. 9 of the thesis) of the next step in an observed state.

A modality m of step i's action is *safe* in Sⁱ when the action can run in
m (its propositional and m's numeric preconditions hold, every effect's
value is defined) and the state after it satisfies Kⁱ⁺¹. Kⁱ⁺¹ does not
depend on step i's modality, so one kernel serves every m: by Prop. 5 the
plan with step i in m is then valid (Observation 7), and with any other
modality it is not. The plan's own modality is safe exactly when the plan
is valid at step i.
"""

from __future__ import annotations

from flexrr.kernel.kernel import KernelSet
from flexrr.simulate.apply import apply, is_applicable
from flexrr.task.task import GroundModality, State


def safe_modalities(kernels: KernelSet, state: State, step: int) -> tuple[GroundModality, ...]:
    """The modalities of step ``step``'s action that keep the rest of the plan valid from ``state`` (Alg. 9)."""
    plan = kernels.plan
    if not 0 <= step < len(plan):
        raise ValueError(f"step {step} is not a step of the plan (0..{len(plan) - 1})")
    task = kernels.task
    action = plan[step].action
    after_kernel = kernels.kernels[step + 1]
    safe: list[GroundModality] = []
    for modality in action.modalities:
        if not is_applicable(task, state, action, modality):
            continue
        if after_kernel.holds(apply(state, action, modality), task.tolerance):
            safe.append(modality)
    return tuple(safe)
