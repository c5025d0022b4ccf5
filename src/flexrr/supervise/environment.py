"""Environments the supervisor acts in: the ``Environment`` protocol, a noisy simulator, a replay.

An environment is observed as an :class:`~flexrr.task.stateio.Observation`
(atoms and fluents by name, so that a real robot's adapter needs no ids and a
changed road can be reported) and executes plan steps. A durative action's
supervisor (ActS, Ch. 9) needs more: :class:`DurativeEnvironment` starts an
action, streams status samples while it runs and lets the modality change.
"""

from __future__ import annotations

import json
import math
import random
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from flexrr.errors import FlexrrError
from flexrr.simulate.apply import apply, numeric_violation, propositional_violation
from flexrr.supervise.events import Event
from flexrr.supervise.noise import NoiseModel
from flexrr.task.ground import ground, ground_step
from flexrr.task.plan import Step
from flexrr.task.stateio import Observation, observation_of, problem_from_observation, state_from_observation
from flexrr.task.task import GroundAction, State, Task

NO_NOISE = NoiseModel()


class ExecutionError(FlexrrError):
    """The environment could not execute a step (its preconditions do not hold in the real world)."""


class Environment(Protocol):
    """What the supervisor needs from the world (Alg. 2): observe it, execute a step in it."""

    def observe(self) -> Observation: ...

    def execute(self, step: Step) -> None: ...


@dataclass(frozen=True, slots=True)
class Sample:
    """A status sample of a running durative action (ActS, §9.4): time and observed fluents."""

    time: float
    fluents: dict[str, float]


class RunningAction(Protocol):
    def samples(self) -> Iterator[Sample]: ...

    def switch(self, modality: str) -> None: ...

    def abort(self) -> None: ...


class DurativeEnvironment(Environment, Protocol):
    """An environment whose actions take time and can be steered while they run."""

    def start(self, step: Step) -> RunningAction: ...


def bind_observation(task: Task, obs: Observation) -> tuple[Task, State]:
    """The observation as a state of ``task``, or of a task re-grounded from it when it changes a static fact."""
    state = state_from_observation(task, obs)
    if state is not None:
        return task, state
    regrounded = ground(task.domain, problem_from_observation(task.problem, obs), tolerance=task.tolerance)
    return regrounded, regrounded.init


def rebind_action(task: Task, action: GroundAction) -> GroundAction:
    """The same ground action in another (re-grounded) task."""
    found = task.action_index.get(action.name)
    if found is not None:
        return found
    schema = task.domain.action(action.schema)
    assert schema is not None
    return ground_step(task, schema, action.args)


class SimulatedEnvironment:
    """The action simulator of §7.1: the model's effects, perturbed by seeded noise, plus scripted events.

    Deterministic for a seed. Noise multiplies the change each step makes to
    a fluent by (1 + ε) (see :mod:`flexrr.supervise.noise`); events apply
    after the step they name (0: before the first).
    """

    def __init__(
        self,
        task: Task,
        noise: NoiseModel = NO_NOISE,
        events: Sequence[Event] = (),
        seed: int = 0,
        start: Observation | None = None,
    ) -> None:
        self.task = task
        self.noise = noise
        self.events = tuple(events)
        self.rng = random.Random(seed)
        self.world = observation_of(task, task.init) if start is None else start
        self.executed = 0
        self._apply_events(0)

    def _apply_events(self, after: int) -> None:
        for event in self.events:
            if event.after_step == after:
                self.world = event.apply(self.world)

    def observe(self) -> Observation:
        return self.world

    def execute(self, step: Step) -> None:
        task, state = bind_observation(self.task, self.world)
        action = rebind_action(task, step.action)
        modality = action.modality(step.modality.name)
        if modality is None:
            raise ExecutionError(f"{step.text()}: no such modality")
        violation = propositional_violation(task, state, action) or numeric_violation(
            task, state, modality, action
        )
        if violation is not None:
            raise ExecutionError(f"{step.text()} cannot run: {violation.condition} does not hold")
        after = apply(state, action, modality, task.tolerance)
        values = list(after.values)
        for f in range(len(values)):
            old, new = state.values[f], after.values[f]
            if new != old and not (math.isnan(old) or math.isnan(new)):
                values[f] = old + (new - old) * self.noise.factor(self.rng, action.schema, task.fluents[f])
        self.world = observation_of(task, State(after.atoms, tuple(values)))
        self.executed += 1
        self._apply_events(self.executed)


class ReplayEnvironment:
    """Plays back the observations of a recorded run (an event log), for tests and real logs."""

    def __init__(self, observations: Sequence[Observation]) -> None:
        if not observations:
            raise ValueError("nothing to replay")
        self.observations = list(observations)
        self.index = 0

    @classmethod
    def from_log(cls, path: str | Path) -> ReplayEnvironment:
        """Observations of every step of a ``flexrr run --log`` file, in order (one per executed step)."""
        statics: dict[str, Any] = {"atoms": [], "fluents": {}}
        seen: dict[int, Observation] = {}
        for line in Path(path).read_text(encoding="utf-8").splitlines():
            if not line.strip():
                continue
            event = json.loads(line)
            if event.get("event") == "start":
                statics = event["static"]
            elif event.get("event") == "step":
                observed = event["observed"]
                atoms = frozenset([*statics["atoms"], *observed["atoms"]])
                fluents = {**statics["fluents"], **observed["fluents"]}
                seen.setdefault(event["executed"], Observation(atoms, fluents))
        return cls([seen[k] for k in sorted(seen)])

    def observe(self) -> Observation:
        return self.observations[min(self.index, len(self.observations) - 1)]

    def execute(self, step: Step) -> None:
        self.index += 1
