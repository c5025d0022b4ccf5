"""How far the world strays from the model, learnt while the plan runs: the supervisor's reserve per goal.

After every executed step the supervisor compares, for each numeric goal
``e ⋈ 0`` of the task, the change of ``e`` the model predicted for the step
(``δ``) with the change observed: the relative error ``(observed − δ) / δ``.
:class:`Deviation` keeps the root-mean-square of those errors per goal, σ̂ —
what an engineer would call the actuator's noise, here measured rather than
declared. The reserve of a goal is ``sigmas × σ̂`` (a factor for
:func:`flexrr.recon.reconfigure.reserve_task`): ``sigmas`` standard
deviations of what the rest of the plan's errors may add up to. A goal the
world never moved against the model (fuel left when only the fuel *account*
is noisy, a memory the plan empties exactly) gets no reserve, and before the
first step none has one.
"""

from __future__ import annotations

import math

from flexrr.task import expr as x
from flexrr.task.task import State, Task


class Deviation:
    """Running root-mean-square of the relative error of each numeric goal's change, step by step."""

    def __init__(self, task: Task) -> None:
        self.goals = task.goal.numeric
        self.squares = [0.0] * len(self.goals)
        self.counts = [0] * len(self.goals)

    def observe(self, before: State, predicted: State, observed: State) -> None:
        """One executed step: the state before it, the model's prediction after it, and what was observed."""
        for k, goal in enumerate(self.goals):
            e = goal.expr
            if goal.op == "=" or not isinstance(e, x.Linear):
                continue
            start = e.evaluate(before.values)
            change = e.evaluate(predicted.values) - start
            if not abs(change) > 1e-9:
                continue
            error = (e.evaluate(observed.values) - start - change) / change
            if math.isfinite(error):
                self.squares[k] += error * error
                self.counts[k] += 1

    def sigma(self, k: int) -> float:
        """σ̂ of goal ``k`` (0 until a step has moved it)."""
        return math.sqrt(self.squares[k] / self.counts[k]) if self.counts[k] else 0.0

    def factors(self, sigmas: float) -> list[float]:
        """The reserve factor of every goal: ``sigmas × σ̂``."""
        return [sigmas * self.sigma(k) for k in range(len(self.goals))]
