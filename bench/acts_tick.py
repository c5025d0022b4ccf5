"""Benchmark: the cost of one ActS tick (estimate, check the invariant, interpret, recognise, control).

ActS polls the rover at 1 Hz (§9.4.2); the issue asks that one tick cost at
most 1/10,000 of that period, a median of 100 µs. The stream is a drive over
terrain whose roughness changes every few tens of seconds (plain, rough,
very rough stretches): roll and pitch follow a mean-reverting random walk
whose step grows with the roughness and with the rover's current speed (read
from the shipped rover knowledge base), so a slow-down that ActS decides
really calms the stream, and the chronicles of the shipped ``acts.kb``
(hazardous-terrain, plain-terrain) are recognised many times per run. The
invariant is the drive's over-all condition (|pitch|, |roll| <= 30,
|d pitch|, |d roll| <= 5); a violating sample is clipped before it is fed, so
every tick runs the whole pipeline (a violation would end the drive). The
safe execution modalities are a precomputed tuple (their kernel check is
timed by bench/kernel_monitoring.py, and ActS calls it only in ticks where a
chronicle is recognised).

Each tick is timed alone with ``time.perf_counter_ns``; the figure is the
median over ``--ticks`` ticks of ``--drives`` drives. The same run times the
Status Estimator alone, as a baseline of what any tick must pay, and reports
each stage's share.

Usage::

    .venv/bin/python bench/acts_tick.py              # 10 drives x 3,600 ticks
    .venv/bin/python bench/acts_tick.py --quick      # 2 drives x 1,000 ticks
    .venv/bin/python bench/acts_tick.py --json

Prints PASS when the median tick is <= 100 µs, and exits 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import platform
import random
import statistics
import sys
import time
from dataclasses import asdict, dataclass

from flexrr.acts.acts import ActS, Tick, invariant_from_action, speed_of
from flexrr.acts.knowledge import load_knowledge
from flexrr.acts.status import Status, StatusEstimator
from flexrr.lang import model as m
from flexrr.supervise.environment import Sample

PERIOD_US = 1_000_000.0
TARGET_US = PERIOD_US / 10_000
MODALITIES = ("safe", "cruise", "agile")
LIMIT = m.Number(30.0)
RATE = m.Number(5.0)


def drive_invariant() -> m.Action:
    """The rover drive's over-all condition of Fig. 9.1 (both signs, as in the rover-acts domain)."""
    r = (m.Term("?r"),)
    comparisons: list[m.Condition] = []
    for name, bound in (
        ("pitch", LIMIT),
        ("roll", LIMIT),
        ("pitch-derivative", RATE),
        ("roll-derivative", RATE),
    ):
        fluent = m.FluentTerm(name, r)
        comparisons.append(m.Comparison("<=", fluent, bound))
        comparisons.append(m.Comparison(">=", fluent, m.Number(-bound.value)))
    return m.Action("drive", (), (), (), (), (), (), (m.Modality("cruise"),), over_all=tuple(comparisons))


@dataclass
class Terrain:
    """A mean-reverting attitude process whose roughness changes by stretches."""

    rng: random.Random
    pitch: float = 0.0
    roll: float = 0.0
    roughness: float = 0.5
    stretch_left: int = 0

    def sample(self, t: float, speed: float) -> Sample:
        if self.stretch_left == 0:
            self.roughness = self.rng.choice((0.3, 0.5, 1.5, 2.5, 3.5))
            self.stretch_left = self.rng.randint(20, 90)
        self.stretch_left -= 1
        step = self.roughness * speed
        new_pitch = 0.85 * self.pitch + self.rng.gauss(0.0, 0.6 * step)
        new_roll = 0.85 * self.roll + self.rng.gauss(0.0, step)
        # keep the stream inside the invariant so every tick runs the whole pipeline
        self.pitch = self.pitch + max(-4.9, min(4.9, new_pitch - self.pitch))
        self.roll = self.roll + max(-4.9, min(4.9, new_roll - self.roll))
        return Sample(t, {"pitch": self.pitch, "roll": self.roll})


@dataclass(frozen=True)
class Result:
    ticks: int
    median_us: float
    p90_us: float
    max_us: float
    estimator_median_us: float
    recognitions: int
    max_live: int
    switches: int
    slowed_percent: float
    period_over_median: float
    target_us: float
    python: str

    @property
    def ok(self) -> bool:
        return self.median_us <= self.target_us


def run(drives: int, ticks: int, seed: int) -> Result:
    kb = load_knowledge("rover")
    invariant = invariant_from_action(drive_invariant(), kb=kb)
    speeds = {mod: speed_of(kb, "drive", mod) for mod in MODALITIES}
    safe = MODALITIES
    costs: list[int] = []
    estimator_costs: list[int] = []
    recognitions = switches = slowed = max_live = 0
    clock = time.perf_counter_ns
    for d in range(drives):
        acts = ActS(kb, "drive", MODALITIES, invariant, safe=lambda: safe)
        acts.start("cruise", 0.0)
        terrain = Terrain(random.Random(seed + d))
        baseline = StatusEstimator(kb)
        for k in range(ticks):
            sample = terrain.sample(float(k), speeds[acts.modality])
            t0 = clock()
            tick: Tick = acts.tick(sample)
            t1 = clock()
            status: Status = baseline.observe(sample)
            t2 = clock()
            costs.append(t1 - t0)
            estimator_costs.append(t2 - t1)
            if tick.violation is not None:
                raise SystemExit(f"drive {d} tick {k}: {tick.violation} (the bench stream must stay inside)")
            recognitions += len(tick.recognised)
            switches += tick.switch_to is not None
            slowed += acts.modality == "safe"
            max_live = max(max_live, acts.reasoner.live())
            del status
    median = statistics.median(costs) / 1000
    return Result(
        ticks=len(costs),
        median_us=median,
        p90_us=statistics.quantiles(costs, n=10)[-1] / 1000,
        max_us=max(costs) / 1000,
        estimator_median_us=statistics.median(estimator_costs) / 1000,
        recognitions=recognitions,
        max_live=max_live,
        switches=switches,
        slowed_percent=100.0 * slowed / len(costs),
        period_over_median=PERIOD_US / median,
        target_us=TARGET_US,
        python=platform.python_version(),
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--drives", type=int, default=10)
    parser.add_argument("--ticks", type=int, default=3600, help="ticks (seconds) per drive")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="2 drives x 1,000 ticks")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    drives, ticks = (2, 1000) if args.quick else (args.drives, args.ticks)
    result = run(drives, ticks, args.seed)
    if args.json:
        print(json.dumps({**asdict(result), "ok": result.ok}, indent=2))
    else:
        print(
            f"ActS tick over {result.ticks} ticks: median {result.median_us:.1f} µs, p90 {result.p90_us:.1f} µs, "
            f"max {result.max_us:.0f} µs; Status Estimator alone {result.estimator_median_us:.1f} µs"
        )
        print(
            f"  {result.recognitions} chronicles recognised, {result.switches} modality switches, "
            f"{result.slowed_percent:.0f} % of the time slowed; at most {result.max_live} partial instances alive"
        )
        print(
            f"  the 1 s control period is {result.period_over_median:,.0f}x the median tick "
            f"(target >= 10,000x, median <= {TARGET_US:.0f} µs): {'PASS' if result.ok else 'FAIL'}"
        )
    return 0 if result.ok else 1


if __name__ == "__main__":
    sys.exit(main())
