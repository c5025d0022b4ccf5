"""Shortcuts through a plan by its kernels: drop the steps whose work the state does not need.

Fikes' triangle tables (§2.1.2 of the thesis) execute, in every state, the
*latest* step whose kernel holds. Run in simulation from a state S ⊨ K⁰, the
same rule shortens a plan: at step i in state S, if S ⊨ Kʲ for some j > i,
steps i … j−1 are not needed (by Prop. 5 the suffix from j reaches the goal
from S) and the run jumps to the latest such j; otherwise step i is applied,
and the state after it satisfies Kⁱ⁺¹ (Kⁱ is Kⁱ⁺¹ regressed through step i).
The invariant S ⊨ Kⁱ thus holds at every position, and the shortened plan
reaches the goal from the first state. Detours of a greedy planner (a flight
there and back, a refuel that a later refuel makes useless) disappear this
way, and so do steps of a patch that the old suffix makes redundant.

Only kernels of suffixes of the plan are tested, and they do not change
when steps before them are dropped: one :class:`KernelSet` serves the whole
run, and the kernels of the shortened plan are those of its kept steps
regressed onto the suffix after the last jump (:func:`prepend`). Each
position tests at most ``window`` kernels, so the cost is O(n · window ·
|K|) for a plan of n steps.
"""

from __future__ import annotations

from dataclasses import dataclass

from flexrr.kernel.kernel import KernelSet
from flexrr.kernel.regress import prepend
from flexrr.simulate.apply import apply
from flexrr.task.plan import Plan, Step
from flexrr.task.task import State


@dataclass(frozen=True, slots=True)
class Shortcut:
    """A shortened plan, its kernels and the positions (in the original plan) of the steps dropped."""

    plan: Plan
    kernels: KernelSet
    dropped: tuple[int, ...]


def shortcut(kernels: KernelSet, state: State, *, window: int = 8) -> Shortcut:
    """The plan of ``kernels`` from ``state`` without the steps the kernels show are not needed.

    ``state`` must satisfy K⁰ (the plan is valid from it). At every position
    the kernels of the next ``window`` positions are tested, the latest
    first; ``window=0`` keeps the plan as it is.
    """
    if window < 0:
        raise ValueError("window must be at least 0")
    task, plan = kernels.task, kernels.plan
    tol = task.tolerance
    if not kernels.kernels[0].holds(state, tol):
        raise ValueError("the state does not satisfy K⁰: the plan is not valid from it")
    n = len(plan)
    kept: list[Step] = []
    dropped: list[int] = []
    jump_to = 0  # the target of the last jump: every step from there on is kept
    kept_before_jump = 0  # how many kept steps precede it
    current = state
    i = 0
    while i < n:
        target = _latest_holding(kernels, current, i, min(n, i + window))
        if target is not None:
            dropped.extend(range(i, target))
            i = jump_to = target
            kept_before_jump = len(kept)
            continue
        step = plan[i]
        current = apply(current, step.action, step.modality)
        kept.append(step)
        i += 1
    if not dropped:
        return Shortcut(plan, kernels, ())
    head = tuple(kept[:kept_before_jump])
    return Shortcut(head + plan[jump_to:], prepend(kernels, head, jump_to), tuple(dropped))


def _latest_holding(kernels: KernelSet, state: State, i: int, last: int) -> int | None:
    """The latest j in i+1 … last with ``state`` ⊨ Kʲ, or None."""
    tol = kernels.task.tolerance
    for j in range(last, i, -1):
        if kernels.kernels[j].holds(state, tol):
            return j
    return None
