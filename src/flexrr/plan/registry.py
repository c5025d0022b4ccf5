"""Planners behind one protocol, by name: the built-in search, ENHSP, or a command template."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from flexrr.deadline import Deadline
from flexrr.plan.external import CommandPlanner, EnhspPlanner
from flexrr.plan.planner import PlanResult, plan
from flexrr.task.task import Goal, State, Task

Progress = Callable[[int, float], None]


class Planner(Protocol):
    """Find a plan from ``state`` to ``goal`` within ``timeout_s`` (seconds, or a :class:`Deadline`)."""

    name: str

    def solve(self, task: Task, state: State, goal: Goal, timeout_s: float | Deadline) -> PlanResult: ...


class BuiltinPlanner:
    """flexrr's own search (:func:`flexrr.plan.planner.plan`)."""

    def __init__(self, search: str = "gbfs", progress: Progress | None = None) -> None:
        self.search = search
        self.progress = progress
        self.name = f"builtin-{search}"

    def solve(self, task: Task, state: State, goal: Goal, timeout_s: float | Deadline) -> PlanResult:
        return plan(task, state, goal, search=self.search, timeout_s=timeout_s, progress=self.progress)


def _builtin(search: str, command: str | None, progress: Progress | None) -> Planner:
    return BuiltinPlanner(search, progress)


def _enhsp(search: str, command: str | None, progress: Progress | None) -> Planner:
    return EnhspPlanner()


def _command(search: str, command: str | None, progress: Progress | None) -> Planner:
    if not command:
        raise ValueError("the 'cmd' planner needs a command template (--planner-cmd)")
    return CommandPlanner(command)


#: Every planner by name: a factory of (search, command template, progress); the CLI's choices.
PLANNERS: dict[str, Callable[[str, str | None, Progress | None], Planner]] = {
    "builtin": _builtin,
    "enhsp": _enhsp,
    "cmd": _command,
}
PLANNER_NAMES = tuple(PLANNERS)


def make_planner(
    name: str, *, search: str = "gbfs", command: str | None = None, progress: Progress | None = None
) -> Planner:
    """A planner by name (:data:`PLANNERS`); ``cmd`` needs the command template."""
    factory = PLANNERS.get(name)
    if factory is None:
        raise ValueError(f"unknown planner '{name}' (known: {', '.join(PLANNERS)})")
    return factory(search, command, progress)
