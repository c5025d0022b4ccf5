"""ActiveSupervision (Alg. 10, 11): a durative step driven on the terrain simulator under ActS.

:class:`TerrainEnvironment` is a :class:`~flexrr.supervise.environment.DurativeEnvironment`:
atomic steps (no ``over all`` condition: Alg. 10 line 12) run in the action
simulator of §7.1 as before; a controllable step — a ``drive`` between two
sites of the terrain — is *started* and runs as a :class:`TerrainRun` that
streams a status sample every ``period_s`` seconds (1 Hz by default), can
switch modality at any sample, and can be aborted.

:func:`supervise_run` is Alg. 10 with Alg. 11 folded into ActS's tick: it
submits the step with the plan's modality, polls the run, hands each
sample to ActS (estimate, check the invariant, interpret, recognise,
control), aborts **in the same tick** the invariant is seen violated, and
switches modality when ActS asks (one change at a time). With ActS *off*
(the thesis' basic architecture) the invariant still aborts the action but
no modality is ever changed. The result is an :class:`ActsRecord`: the
samples, chronicles and switches, the outcome and how far the rover got —
the ``acts`` record of the event log.

When a run ends the environment's world follows what happened (§9.5.2):
every numeric effect of the action is taken in proportion to the distance
driven in each modality — a drive's time is distance / speed and its power
consumption per second is the modality's, so the time and power a
slow-down costs are the simulated ones, an *endogenous* delay FLEX-RR sees
after the action. A completed drive has its propositional effects; an
aborted one only its delete effects (the rover has left A and is not at B),
which makes the rest of the plan invalid: an abort is a failure that goes
to replanning (§9.4). The status fluents of the domain (``(pitch r1)``,
``(roll-derivative r1)``, …) take the last estimated status.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from flexrr.acts.acts import ActS, Heuristic, invariant_from_action
from flexrr.acts.knowledge import Direction, KnowledgeBase
from flexrr.errors import UsageError
from flexrr.simulate.apply import apply, propositional_violation
from flexrr.supervise.environment import (
    NO_NOISE,
    ExecutionError,
    Sample,
    SimulatedEnvironment,
    bind_observation,
)
from flexrr.supervise.events import Event
from flexrr.supervise.noise import NoiseModel
from flexrr.task.plan import Step
from flexrr.task.stateio import Observation, observation_of
from flexrr.task.task import GroundAction, State, Task
from flexrr.terrain.dem import Grid, Terrain
from flexrr.terrain.paths import PathPlanner
from flexrr.terrain.rover import DEFAULT_ROVER, Drive, Profile, Rover

DEFAULT_PERIOD_S = 1.0
#: The quantities the Fig. 9.1 invariant bounds by a derivative, as logged (degrees per second).
DERIVATIVE_LIMITS = ("pitch-derivative", "roll-derivative")


def controllable(action: GroundAction) -> bool:
    """A durative, controllable action: one with an ``over all`` condition (Alg. 10 line 2)."""
    return bool(action.over_all_num or action.over_all_pos or action.over_all_neg)


@dataclass(frozen=True, slots=True)
class SampleRecord:
    """One tick of a supervised run, as logged: the estimated status and the modality in force."""

    t: float
    pitch: float
    roll: float
    dpitch: float
    droll: float
    modality: str

    def as_json(self) -> dict[str, Any]:
        return {
            "t": self.t,
            "pitch": round(self.pitch, 4),
            "roll": round(self.roll, 4),
            "dpitch": round(self.dpitch, 4),
            "droll": round(self.droll, 4),
            "modality": self.modality,
        }


@dataclass(frozen=True, slots=True)
class ActsRecord:
    """What happened during one supervised durative step (the ``acts`` record of the event log)."""

    action: str
    outcome: str  # "completed" | "aborted"
    progress: float
    duration_s: float
    limit: dict[str, float]
    samples: tuple[SampleRecord, ...]
    chronicles: tuple[tuple[float, str, str], ...]  # (t, chronicle, direction)
    switches: tuple[tuple[float, str, str], ...]  # (t, from, to)
    violation: str | None = None
    driven_m: dict[str, float] = field(default_factory=dict)
    acts_on: bool = True

    @property
    def completed(self) -> bool:
        return self.outcome == "completed"

    def slowed_fraction(self, slow: Sequence[str]) -> float:
        """The share of the distance driven in one of the ``slow`` modalities."""
        total = sum(self.driven_m.values())
        return sum(v for k, v in self.driven_m.items() if k in slow) / total if total > 0 else 0.0

    def as_json(self, step: int) -> dict[str, Any]:
        return {
            "event": "acts",
            "kind": "acts",
            "step": step,
            "action": self.action,
            "acts": self.acts_on,
            "limit": self.limit,
            "samples": [s.as_json() for s in self.samples],
            "chronicles": [{"t": t, "name": n, "direction": d} for t, n, d in self.chronicles],
            "switches": [{"t": t, "from": a, "to": b} for t, a, b in self.switches],
            "outcome": self.outcome,
            "violation": self.violation,
            "progress": round(self.progress, 6),
            "duration": round(self.duration_s, 6),
            "driven_m": {k: round(v, 6) for k, v in self.driven_m.items()},
        }


class TerrainRun:
    """A drive in progress on the terrain (a :class:`~flexrr.supervise.environment.RunningAction`)."""

    def __init__(
        self,
        drive: Drive,
        modality: str,
        speeds: Mapping[str, float],
        period_s: float = DEFAULT_PERIOD_S,
        on_end: Any = None,
    ) -> None:
        if modality not in speeds:
            raise UsageError(f"the knowledge base gives no speed for modality {modality}")
        self.drive = drive
        self.modality = modality
        self.speeds = dict(speeds)
        self.period_s = period_s
        self.aborted = False
        self.ended = False
        self._on_end = on_end

    @property
    def progress(self) -> float:
        return self.drive.progress

    @property
    def time(self) -> float:
        return self.drive.time

    def samples(self) -> Iterator[Sample]:
        """A sample at the start, then one every period until the end of the path or an abort."""
        while True:
            pitch, roll = self.drive.attitude()
            yield Sample(self.drive.time, {"pitch": pitch, "roll": roll})
            if self.aborted or self.drive.done:
                break
            self.drive.advance(self.speeds[self.modality], self.modality, self.period_s)
        self._end()

    def switch(self, modality: str) -> None:
        if modality not in self.speeds:
            raise UsageError(f"the knowledge base gives no speed for modality {modality}")
        self.modality = modality

    def abort(self) -> None:
        """Stop here (the functional layer's abort completes at once in the simulator)."""
        self.aborted = True
        self._end()

    def _end(self) -> None:
        if not self.ended:
            self.ended = True
            if self._on_end is not None:
                self._on_end(self)


@dataclass(frozen=True, slots=True)
class TerrainSetup:
    """Everything the terrain environment needs beyond the task: the maps, the rover, speeds and seeds."""

    terrain: Terrain
    real: Grid
    speeds: Mapping[str, float]
    rover: Rover = DEFAULT_ROVER
    seed: int = 0
    period_s: float = DEFAULT_PERIOD_S
    kb: KnowledgeBase | None = None


class TerrainEnvironment:
    """Durative drives on the terrain simulator, atomic steps in the action simulator (§7.1, §9.6)."""

    def __init__(
        self,
        task: Task,
        setup: TerrainSetup,
        noise: NoiseModel = NO_NOISE,
        events: Sequence[Event] = (),
    ) -> None:
        self.task = task
        self.setup = setup
        self.base = SimulatedEnvironment(task, noise, events, seed=setup.seed)
        self.planner = PathPlanner(setup.terrain.nominal, setup.terrain.cell_m, setup.rover)
        self.profiles: dict[tuple[str, str], Profile] = {}
        self.drives = 0
        self.records: list[ActsRecord] = []

    def observe(self) -> Observation:
        return self.base.observe()

    def execute(self, step: Step) -> None:
        """An atomic step, or a controllable one run to its end in its own modality (no supervisor)."""
        if not controllable(step.action):
            self.base.execute(step)
            return
        run = self.start(step)
        for _ in run.samples():
            pass

    def sites_of(self, action: GroundAction) -> tuple[str, str]:
        """The (from, to) sites of a drive: its first and last arguments that are terrain sites."""
        on_map = [a for a in action.args if a in self.setup.terrain.sites]
        if len(on_map) < 2:
            raise ExecutionError(
                f"{action.name}: its sites are not on the terrain ({', '.join(action.args)})"
            )
        return on_map[0], on_map[-1]

    def profile(self, start: str, end: str) -> Profile:
        """The rover's attitude along the path planned on D_init, on the real map."""
        key = (start, end)
        found = self.profiles.get(key)
        if found is None:
            sites = self.setup.terrain.sites
            cells = self.planner.cells(sites[start], sites[end])
            if cells is None or len(cells) < 2:
                raise ExecutionError(f"the path planner finds no path from {start} to {end} on D_init")
            found = self.planner.profile(cells, self.setup.real)
            self.profiles[key] = found
        return found

    def start(self, step: Step) -> TerrainRun:
        """Submit a drive to the functional layer in the step's modality (Alg. 10 line 1)."""
        task, state = bind_observation(self.task, self.base.observe())
        violation = propositional_violation(task, state, step.action)
        if violation is not None:
            raise ExecutionError(f"{step.text()} cannot run: {violation.condition} does not hold")
        start, end = self.sites_of(step.action)
        drive = Drive(self.profile(start, end), seed=self.setup.seed * 1_000_003 + self.drives)
        self.drives += 1

        def finish(run: TerrainRun) -> None:
            self._finish(task, state, step, run)

        return TerrainRun(drive, step.modality.name, self.setup.speeds, self.setup.period_s, finish)

    def _finish(self, task: Task, state: State, step: Step, run: TerrainRun) -> None:
        action = step.action
        length = run.drive.profile.length
        values = list(state.values)
        for name, metres in run.drive.driven.items():
            modality = action.modality(name)
            if modality is None or length <= 0:
                continue
            after = apply(state, action, modality).values
            share = metres / length
            for f, (old, new) in enumerate(zip(state.values, after, strict=True)):
                if new != old and not (math.isnan(old) or math.isnan(new)):
                    values[f] += (new - old) * share
        completed = not run.aborted and run.drive.done
        atoms = (state.atoms - action.delete) | action.add if completed else state.atoms - action.delete
        self.base.world = observation_of(task, State(frozenset(atoms), tuple(values)))
        self.base.executed += 1


@dataclass(frozen=True, slots=True)
class ActsOptions:
    """How a durative step is supervised: ActS on (active control) or off (invariants only), tie-breaking."""

    enabled: bool = True
    heuristic: Heuristic = Heuristic.THESIS


def derivative_limits(action: GroundAction, task: Task) -> dict[str, float]:
    """The bounds the invariant sets on ``pitch-derivative`` and ``roll-derivative`` (for the log and plots)."""
    from flexrr.lang import model as m

    schema = task.domain.action(action.schema)
    out: dict[str, float] = {}
    for c in schema.over_all if schema is not None else ():
        bounded = (
            isinstance(c, m.Comparison) and isinstance(c.lhs, m.FluentTerm) and isinstance(c.rhs, m.Number)
        )
        if bounded and c.lhs.function in DERIVATIVE_LIMITS and c.op in ("<", "<="):  # type: ignore[union-attr]
            out[c.lhs.function] = min(out.get(c.lhs.function, math.inf), c.rhs.value)  # type: ignore[union-attr]
    return out


def make_acts(
    kb: KnowledgeBase,
    task: Task,
    action: GroundAction,
    options: ActsOptions = ActsOptions(),
    safe: Any = None,
    room: Any = None,
) -> ActS:
    """ActS for one durative action of ``task``: its modalities in MMA order, its over-all invariant."""
    invariant = invariant_from_action(action, kb=kb, task=task)
    modalities = [m.name for m in action.modalities]
    return ActS(kb, action.schema, modalities, invariant, safe=safe, room=room, heuristic=options.heuristic)


def slow_modalities(acts: ActS, nominal: str) -> tuple[str, ...]:
    """The modalities slower than the plan's (the "reduced speed" of Fig. 9.8c)."""
    speeds = acts.controller.speeds
    return tuple(m for m, v in speeds.items() if v < speeds[nominal])


def supervise_run(
    run: TerrainRun, acts: ActS, action: str, limit: Mapping[str, float], options: ActsOptions = ActsOptions()
) -> ActsRecord:
    """Alg. 10: poll ``run`` every period, abort on an invariant violation, switch when ActS says so.

    ``run`` has been submitted in the plan's modality. ActS's Monitoring
    (Alg. 11) and Active-Controller (Alg. 12) run in :meth:`ActS.tick`; with
    ``options.enabled`` false only the Status Estimator and the invariant
    check run (the thesis' basic architecture: the same aborts, no control).
    """
    nominal = run.modality
    acts.start(nominal, run.time)
    samples: list[SampleRecord] = []
    chronicles: list[tuple[float, str, str]] = []
    switches: list[tuple[float, str, str]] = []
    violation: str | None = None
    for sample in run.samples():
        if options.enabled:
            tick = acts.tick(sample)
            st, found = tick.status, tick.violation
        else:  # the basic architecture: status estimation and the invariant only
            st = acts.estimator.observe(sample)
            found = acts.invariant(st)
        samples.append(
            SampleRecord(
                st.time,
                st.value("pitch"),
                st.value("roll"),
                st.derivative("pitch"),
                st.derivative("roll"),
                run.modality,
            )
        )
        if found is not None:
            violation = found
            run.abort()  # Alg. 10 lines 6-8: in this very tick
            break
        if not options.enabled:
            continue
        for r in tick.recognised:
            chronicles.append((r.time, r.chronicle, r.direction.value))
        if tick.switch_to is not None and tick.switch_to != run.modality:
            switches.append((tick.time, run.modality, tick.switch_to))
            run.switch(tick.switch_to)
    outcome = "aborted" if run.aborted else "completed"
    return ActsRecord(
        action,
        outcome,
        run.progress,
        run.drive.moving_s,
        dict(limit),
        tuple(samples),
        tuple(chronicles),
        tuple(switches),
        violation,
        dict(run.drive.driven),
        options.enabled,
    )


__all__ = [
    "ActsOptions",
    "ActsRecord",
    "Direction",
    "TerrainEnvironment",
    "TerrainRun",
    "TerrainSetup",
    "controllable",
    "make_acts",
    "supervise_run",
]


def _safe_names(task: Task, plan: Any, state: State, i: int) -> tuple[str, ...]:
    """Def. 18 / Alg. 9: the safe execution modalities of step ``i`` from the numeric kernels (all, if none)."""
    from flexrr.kernel.regress import compute_kernels
    from flexrr.kernel.safe import safe_modalities

    try:
        kernels = compute_kernels(task, plan)
        return tuple(m.name for m in safe_modalities(kernels, state, i))
    except (ValueError, NotImplementedError):  # a plan the kernels cannot regress: no preference
        return tuple(m.name for m in plan[i].action.modalities)


def _room_of(task: Task, plan: Any, state: State, i: int) -> Any:
    """§9.4.2's domain-independent heuristic: the room modality m leaves in K^(i+1) after step ``i``.

    The room is the smallest margin of K^(i+1)'s numeric comparisons in the
    state the model predicts after the step in m (``expr >= 0``: expr;
    ``expr <= 0``: -expr; ``=``: -|expr|); -inf when m is not applicable.
    """
    from flexrr.kernel.regress import compute_kernels
    from flexrr.simulate.apply import is_applicable

    kernels = compute_kernels(task, plan)
    comparisons = kernels.kernels[i + 1].num.comparisons
    action = plan[i].action

    def room(name: str) -> float:
        modality = action.modality(name)
        if modality is None or not is_applicable(task, state, action, modality):
            return -math.inf
        values = apply(state, action, modality).values
        margins = []
        for c in comparisons:
            v = c.expr.evaluate(values)
            margins.append(v if c.op in (">", ">=") else -v if c.op in ("<", "<=") else -abs(v))
        return min(margins, default=0.0)

    return room


def supervise_step(supervisor: Any, state: State, i: int, step: Step) -> ActsRecord:
    """Run step ``i`` of FLEX-RR's plan under ActS in its durative environment, and log the ``acts`` record.

    ActS is guided by the safe execution modalities of the step in the
    observed state (computed only when a chronicle asks for a change).
    """
    env = supervisor.env
    setup = getattr(env, "setup", None)
    kb = setup.kb if setup is not None and setup.kb is not None else _default_kb()
    task, plan = supervisor.task, supervisor.plan
    options = ActsOptions(supervisor.config.acts_control, Heuristic(supervisor.config.acts_heuristic))
    room = _room_of(task, plan, state, i) if options.heuristic is Heuristic.MOST_ROOM else None
    acts = make_acts(
        kb, task, step.action, options, safe=lambda: _safe_names(task, plan, state, i), room=room
    )
    run = env.start(step)
    record = supervise_run(run, acts, step.text(), derivative_limits(step.action, task), options)
    supervisor.log.write(record.as_json(i))
    return record


def _default_kb() -> KnowledgeBase:
    from flexrr.acts.knowledge import load_knowledge

    return load_knowledge("rover")
