"""The §9.6 campaign: ActS off and on over easy and difficult drives at six DEM noise degrees.

6 noise degrees (10 … 15 cm) × (160 easy + 160 difficult) drives × ActS
off / on = 3,840 simulated drives. The drives of one degree are spread over
:data:`BATCHES` terrains of their own (so the 1,920 drives all differ in
their start, end and length, as in the thesis), :data:`PER_BATCH` drives
of a class per terrain. One job runs one batch — one terrain, one class,
ActS off or on — so that a terrain and its paths are made once per job, not
per drive; its row holds every drive's outcome in ``stats["drives"]``. A
terrain is D_init from :func:`flexrr.terrain.dem.generate_nominal` with 20
random sites (15 more, twice, when it has too few missions of a class; then
the next map of a derived seed), and a real
map D_init + correlated noise of the job's degree; ActS off and on drive
the same real map with the same sensor noise, so the comparison is paired.

``--smoke``: one terrain per degree and 5 drives per class.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np

from flexrr.experiment.job import Job, Selection
from flexrr.experiment.params import ActsParams
from flexrr.experiment.row import ActsStats, DriveResult, RowOutcome, RunRow
from flexrr.experiment.tables import Summary, SummaryTable, TableRow
from flexrr.terrain.dem import NOISE_DEGREES_M, Terrain, generate_nominal, real_map
from flexrr.terrain.missions import CLASSES, Mission, find_missions, random_sites
from flexrr.terrain.paths import PathPlanner

BATCHES = 8
PER_BATCH = 20
SMOKE_BATCHES = 1
SMOKE_PER_BATCH = 5
SIZE = 256
SITES = 20
CONFIGS = ("acts-off", "acts-on")
JOB_LIMIT_S = 300.0

#: The thesis' statements of §9.6 (Fig. 9.8), checked against our data by :func:`acts_summary`.
CLAIMS = (
    "ActS improves success and progress at every noise degree",
    "in difficult cases the gain is significant even for small deviations, in easy ones mainly for larger",
    "the share of the path at reduced speed grows with the noise and is larger in difficult cases",
)


def terrain_seed(degree: int, batch: int) -> int:
    return 9600 + 100 * degree + batch


def acts_jobs(selection: Selection) -> list[Job]:
    """Every job of the §9.6 campaign: degree × terrain × class × ActS off/on."""
    batches, per = (SMOKE_BATCHES, SMOKE_PER_BATCH) if selection.smoke else (BATCHES, PER_BATCH)
    if selection.limit is not None:
        per = min(per, selection.limit)
    jobs = []
    for d, sigma in enumerate(NOISE_DEGREES_M):
        for b in range(batches):
            seed = terrain_seed(d, b)
            for kind in CLASSES:
                for config in CONFIGS:
                    jobs.append(
                        Job(
                            "acts",
                            selection.smoke,
                            f"acts-{kind}-{round(sigma * 100)}cm-t{b}",
                            config,
                            "rover",
                            kind,
                            JOB_LIMIT_S,
                            SIZE,
                            seed,
                            seed,
                            sigma,
                            None,
                            params=ActsParams(per),
                        )
                    )
    return jobs


@lru_cache(maxsize=4)
def campaign_terrain(seed: int, per: int) -> tuple[Terrain, tuple[Mission, ...], PathPlanner]:
    """The terrain of a batch and ``per`` missions of each class on it (the same for every job of the batch)."""
    from flexrr.acts.acts import speed_of
    from flexrr.acts.knowledge import load_knowledge

    cruise = speed_of(load_knowledge("rover"), "drive", "cruise")
    for variant in range(4):  # a map too gentle (or too rough) for enough missions of a class: the next one
        nominal = generate_nominal(seed + 100_000 * variant, SIZE)
        planner = PathPlanner(nominal, 1.0)
        rng = np.random.default_rng(seed + 100_000 * variant)
        sites = random_sites(nominal.shape, SITES, rng)
        for _ in range(3):
            terrain = Terrain(nominal, 1.0, sites)
            missions = find_missions(terrain, cruise, dict.fromkeys(CLASSES, per), planner=planner)
            if all(sum(m.kind == k for m in missions) >= per for k in CLASSES):
                return terrain, tuple(missions), planner
            extra = random_sites(nominal.shape, 15, rng).values()
            sites = {**sites, **{f"s{len(sites) + i}": v for i, v in enumerate(extra)}}
    return terrain, tuple(missions), planner


def drive_missions(
    terrain: Terrain, missions: list[Mission], planner: PathPlanner, real: Any, acts_on: bool, seed: int
) -> list[DriveResult]:
    """Drive each mission on ``real`` at cruise under ActS on or off; one result per drive."""
    from flexrr.acts.acts import ActS, speed_of
    from flexrr.acts.knowledge import load_knowledge
    from flexrr.acts.supervision import ActsOptions, TerrainRun, slow_modalities, supervise_run
    from flexrr.terrain.rover import Drive

    kb = load_knowledge("rover")
    invariant = rover_invariant()
    modalities = [m.name for m in kb.action("drive").modalities]
    speeds = {m: speed_of(kb, "drive", m) for m in modalities}
    out = []
    for k, mission in enumerate(missions):
        profile = planner.profile(np.asarray(mission.cells, dtype=np.float64), real)
        run = TerrainRun(Drive(profile, seed * 1000 + k), "cruise", speeds)
        acts = ActS(kb, "drive", modalities, invariant)
        record = supervise_run(run, acts, mission.name, {}, ActsOptions(enabled=acts_on))
        out.append(
            DriveResult(
                mission=mission.name,
                length_m=round(mission.length_m, 2),
                hazard=round(mission.hazard, 3),
                completed=record.completed,
                progress=round(record.progress, 4),
                slowed=round(record.slowed_fraction(slow_modalities(acts, "cruise")), 4),
                violation=record.violation,
                duration_s=round(record.duration_s, 2),
                switches=len(record.switches),
            )
        )
    return out


@lru_cache(maxsize=1)
def rover_invariant() -> Any:
    """The over-all invariant of the shipped rover-acts drive (Fig. 9.1)."""
    from flexrr import domains
    from flexrr.acts.acts import invariant_from_action
    from flexrr.acts.knowledge import load_knowledge
    from flexrr.lang.load import load_domain

    schema = load_domain(domains.resolve_domain("rover-acts")).action("drive")
    assert schema is not None
    return invariant_from_action(schema, kb=load_knowledge("rover"))


def acts_job(job: Job) -> RunRow:
    """One batch: the job's class of drives on its terrain, at its noise degree, ActS off or on."""
    assert job.seed is not None and job.noise_level is not None
    per = job.params_as(ActsParams).drives
    terrain, missions, planner = campaign_terrain(job.seed, per)
    mine = [m for m in missions if m.kind == job.variant][:per]
    real = real_map(terrain.nominal, float(job.noise_level), job.seed)
    drives = drive_missions(terrain, mine, planner, real, job.config == "acts-on", job.seed)
    n = len(drives)
    return replace(
        job.row(
            RowOutcome.DONE if n == per else RowOutcome.SHORT,
            None if n == per else f"the terrain has only {n} {job.variant} missions",
        ),
        plan_length=n,
        final_length=sum(d.completed for d in drives),
        stats=ActsStats(tuple(drives)),
        seed_info={"terrain_seed": job.seed, "noise_seed": job.seed, "noise_m": job.noise_level},
    )


def _pct(values: list[float]) -> float | None:
    return 100.0 * sum(values) / len(values) if values else None


@dataclass(frozen=True, slots=True)
class ActsGroup:
    """The drives of one (noise degree, class, configuration): how many, success %, progress %, slowed %."""

    noise_cm: float
    kind: str
    config: str
    drives: int
    success: float | None
    progress: float | None
    slowed: float | None

    def table_row(self) -> TableRow:
        doc = asdict(self)
        doc["class"] = doc.pop("kind")
        return doc


@dataclass(frozen=True, slots=True)
class ClaimCheck:
    """What our data say of the §9.6 claims, for one class of drives."""

    kind: str
    success_gain_every_degree: bool
    progress_gain_every_degree: bool
    success_gain_pp: str
    gain_smallest_noise_pp: float
    gain_largest_noise_pp: float
    slowed_grows_with_noise: bool
    slowed_pct: str

    def table_row(self) -> TableRow:
        doc = asdict(self)
        doc["class"] = doc.pop("kind")
        return doc


def aggregate(rows: list[RunRow]) -> dict[tuple[float, str, str], ActsGroup]:
    """Per (noise degree, class, configuration): drives, success %, progress %, slowed %."""
    groups: dict[tuple[float, str, str], list[DriveResult]] = {}
    for r in rows:
        drives = list(r.stats.drives) if isinstance(r.stats, ActsStats) else []
        key = (round(float(r.noise_level or 0.0), 4), r.variant, r.config)
        groups.setdefault(key, []).extend(drives)
    out = {}
    for key, drives in sorted(groups.items()):
        out[key] = ActsGroup(
            noise_cm=round(key[0] * 100, 1),
            kind=key[1],
            config=key[2],
            drives=len(drives),
            success=_pct([float(d.completed) for d in drives]),
            progress=_pct([float(d.progress) for d in drives]),
            slowed=_pct([float(d.slowed) for d in drives]),
        )
    return out


def claim_checks(table: dict[tuple[float, str, str], ActsGroup]) -> list[ClaimCheck]:
    """Each §9.6 claim, per class, with what our data say."""
    degrees = sorted({k[0] for k in table})
    checks = []
    for kind in CLASSES:
        pairs = [
            (table[(d, kind, "acts-off")], table[(d, kind, "acts-on")])
            for d in degrees
            if (d, kind, "acts-off") in table and (d, kind, "acts-on") in table
        ]
        if not pairs:
            continue
        gains = [(b.success or 0.0) - (a.success or 0.0) for a, b in pairs]
        progress = [(b.progress or 0.0) - (a.progress or 0.0) for a, b in pairs]
        slowed = [b.slowed or 0.0 for _, b in pairs]
        checks.append(
            ClaimCheck(
                kind=kind,
                success_gain_every_degree=all(g > 0 for g in gains),
                progress_gain_every_degree=all(g > 0 for g in progress),
                success_gain_pp=" ".join(f"{g:+.0f}" for g in gains),
                gain_smallest_noise_pp=gains[0],
                gain_largest_noise_pp=gains[-1],
                slowed_grows_with_noise=slowed[-1] > slowed[0],
                slowed_pct=" ".join(f"{s:.1f}" for s in slowed),
            )
        )
    return checks


def acts_summary(rows: list[RunRow]) -> Summary:
    """The §9.6 figures as tables: Fig. 9.8 a-c per degree, class and configuration; the claims."""
    table = aggregate(rows)
    columns = (
        ("noise_cm", "noise cm"),
        ("class", "class"),
        ("config", "ActS"),
        ("drives", "drives"),
        ("success", "success %"),
        ("progress", "progress %"),
        ("slowed", "slowed %"),
    )
    check_columns = (
        ("class", "class"),
        ("success_gain_every_degree", "success ↑ every degree"),
        ("progress_gain_every_degree", "progress ↑ every degree"),
        ("success_gain_pp", "success gain (pp) by degree"),
        ("slowed_grows_with_noise", "slowed ↑ with noise"),
        ("slowed_pct", "slowed % by degree"),
    )
    return Summary(
        "acts",
        (
            SummaryTable(
                "§9.6 ActS off / on (Fig. 9.8 a-c)", columns, tuple(g.table_row() for g in table.values())
            ),
            SummaryTable("§9.6 claims", check_columns, tuple(c.table_row() for c in claim_checks(table))),
        ),
    )


#: Fig. 9.7's drive: navigate(A, B) of the running example (§9.5), on the Situation B terrain with 5 cm of
#: DEM error, seed 1 — ActS off aborts on the roll derivative, ActS on slows down and completes.
FIG_9_7_TERRAIN, FIG_9_7_NOISE_CM, FIG_9_7_SEED = "situation-b", 5.0, 1


def example_drive(
    acts_on: bool,
    terrain: str = FIG_9_7_TERRAIN,
    noise_cm: float = FIG_9_7_NOISE_CM,
    seed: int = FIG_9_7_SEED,
) -> Any:
    """The drive of the running example (rover-acts fig9-6, step 0) under ActS on or off: its ActsRecord."""
    from flexrr import domains
    from flexrr.acts.acts import speed_of
    from flexrr.acts.knowledge import load_knowledge
    from flexrr.acts.supervision import (
        ActsOptions,
        TerrainEnvironment,
        TerrainSetup,
        derivative_limits,
        make_acts,
        supervise_run,
    )
    from flexrr.loading import load
    from flexrr.terrain import store

    loaded = load("rover-acts", "fig9-6", "fig9-6")
    task, plan = loaded.task, loaded.plan
    assert plan is not None
    land, _, _ = store.load(domains.root() / "rover-acts" / terrain)
    base = land.real if land.real is not None else land.nominal
    kb = load_knowledge("rover")
    speeds = {m.name: speed_of(kb, "drive", m.name) for m in kb.action("drive").modalities}
    env = TerrainEnvironment(
        task, TerrainSetup(land, real_map(base, noise_cm / 100, seed), speeds, seed=seed, kb=kb)
    )
    step = plan[0]
    options = ActsOptions(enabled=acts_on)
    acts = make_acts(kb, task, step.action, options)
    return supervise_run(env.start(step), acts, step.text(), derivative_limits(step.action, task), options)
