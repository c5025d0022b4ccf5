"""The suites of each campaign as job lists: which cases, which configurations, which budgets and limits.

A :class:`Job` is everything a worker needs to run one (case, configuration)
pair — names and seeds, not objects: the case is rebuilt in the worker from
its generator arguments (the generators are deterministic), so a job is a
small JSON document that travels to a local process or a Dask worker alike.

Budgets are the thesis' (§7.1: ReCon 30 s, Replan 170 s, FLEX-REPLAN 200 s;
§7.3-7.4: 60 s; §8.5 as ``bench/kernel_replanning.py``: patch 30 s, scratch
170 s, original plan 300 s) times a scale: ``--budget-scale`` times
:data:`SMOKE_SCALE` for ``--smoke``. A job's hard wall-time limit is its
total budget times :data:`LIMIT_FACTOR` plus :data:`LIMIT_MARGIN_S`: a job
that is still running then is killed and recorded as ``timeout``.

The §7.2 suites are :func:`competence_cases`; see its docstring for how a
case's noise is chosen.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from flexrr.experiment.job import Job as Job  # re-exported: where campaigns have always found them
from flexrr.experiment.job import Selection as Selection
from flexrr.experiment.params import CompetenceParams, KernelParams, ScalingParams
from flexrr.generate import Generated, generate, scaling_suite
from flexrr.loading import load_text

if TYPE_CHECKING:
    from flexrr.task.plan import Plan
    from flexrr.task.task import Task

log = logging.getLogger(__name__)

CAMPAIGNS = ("competence", "scaling", "optimise", "kernel-replanning", "acts")

#: The §7.2 suites: ``slack`` (the bounds re-drawn with room for the noise, the default) and ``tight``
#: (the generators' own bounds, as App. B draws them). The tight suite's rows are stored as the campaign
#: :data:`TIGHT_CAMPAIGN`, beside the default's, in the same database.
SUITES = ("slack", "tight")
TIGHT_CAMPAIGN = "competence-tight"

#: A job's hard limit: LIMIT_FACTOR × its budget + LIMIT_MARGIN_S seconds (setup, grounding, checks).
LIMIT_FACTOR = 2.0
LIMIT_MARGIN_S = 20.0

# §7.1 budgets (seconds)
RECON_BUDGET_S = 30.0
REPLAN_BUDGET_S = 170.0
FLEX_REPLAN_BUDGET_S = 200.0
# §7.3, §7.4
SCALING_BUDGET_S = 60.0
# §8.5 (bench/kernel_replanning.py)
KERNEL_PATCH_BUDGET_S = 30.0
KERNEL_SCRATCH_BUDGET_S = 170.0
KERNEL_PLAN_BUDGET_S = 300.0

COMPETENCE_DOMAINS = ("zenotravel", "driverlog", "rover")
COMPETENCE_CONFIGS = ("flex-rr", "flex-r", "flex-replan")
SCALING_DOMAINS = ("rover", "driverlog")
SCALING_BACKENDS = ("auto", "search", "smt", "milp")
KERNEL_VARIANTS = ("normal", "hard")
KERNEL_CONFIGS = ("kernel", "kernel+", "scratch")
#: §8.5's bounded price: a kernel+ repair's CPU ≤ scratch's × (1 + this).
KERNEL_OVERHEAD = 0.10
KERNEL_PROBLEMS = tuple(range(14, 21))
KERNEL_LEVELS = (0.10, 0.25, 0.50, 0.75, 1.00)

#: §7.4 criteria: minimise this fluent (Rover: communication cost; DriverLog: fuel used).
OBJECTIVE = {"rover": "comm_cost", "driverlog": "fuel-used"}

#: Run-time noise of §7.2 (``flexrr.supervise.noise`` syntax): two-sided Gaussian on the fluents that
#: model time and resource use, ``{level}`` the relative standard deviation.
NOISE = {
    "zenotravel": "time-spent:gauss:{level},total-fuel-used:gauss:{level}",
    "driverlog": "time-spent:gauss:{level},fuel-used:gauss:{level}",
    "rover": "time:gauss:{level},power:gauss:{level},powerc:gauss:{level}",
}
NOISE_LEVEL = 0.05
#: Noise seeds tried per case (the first that meets §7.2's condition is used).
NOISE_SEEDS = 20

# How many cases ``--smoke`` keeps per domain (and variant).
SMOKE_CASES = {"competence": 2, "scaling": 4, "optimise": 4, "kernel-replanning": 2}


def limit_for(budget_s: float) -> float:
    return LIMIT_FACTOR * budget_s + LIMIT_MARGIN_S


def spread(items: Sequence[Any], count: int | None) -> list[Any]:
    """At most ``count`` items spread evenly over ``items`` (all of them when ``count`` is None)."""
    if count is None or len(items) <= count:
        return list(items)
    if count <= 0:
        return []
    step = len(items) / count
    return [items[int(k * step + step / 2)] for k in range(count)]


def domains_of(campaign: str, wanted: tuple[str, ...] | None) -> tuple[str, ...]:
    known = {
        "competence": COMPETENCE_DOMAINS,
        "scaling": SCALING_DOMAINS,
        "optimise": SCALING_DOMAINS,
        "kernel-replanning": ("zenotravel",),
        "acts": ("rover",),
    }[campaign]
    if wanted is None:
        return known
    unknown = [d for d in wanted if d not in known]
    if unknown:
        raise ValueError(
            f"campaign {campaign} has no domain {', '.join(unknown)} (known: {', '.join(known)})"
        )
    return tuple(d for d in known if d in wanted)


def stored_campaign(campaign: str, suite: str) -> str:
    """The campaign name the rows of ``campaign`` on ``suite`` are stored under (``competence-tight``)."""
    if suite not in SUITES:
        raise ValueError(f"unknown suite '{suite}' (known: {', '.join(SUITES)})")
    if suite == "slack":
        return campaign
    if campaign != "competence":
        raise ValueError(f"only the competence campaign has a {suite} suite")
    return TIGHT_CAMPAIGN


def jobs_for(campaign: str, selection: Selection) -> list[Job]:
    """Every job of ``campaign`` for ``selection``, in a deterministic order."""
    if campaign == TIGHT_CAMPAIGN:
        return competence_jobs(replace(selection, suite="tight"))
    if campaign == "competence":
        return competence_jobs(selection)
    if campaign in ("scaling", "optimise"):
        return scaling_jobs(selection, optimise=campaign == "optimise")
    if campaign == "kernel-replanning":
        return kernel_jobs(selection)
    if campaign == "acts":  # §9.6 (flexrr.experiment.acts)
        from flexrr.experiment.acts import acts_jobs

        return acts_jobs(selection)
    raise ValueError(f"unknown campaign '{campaign}' (known: {', '.join(CAMPAIGNS)})")


# ---------------------------------------------------------------------------------------- §7.2


@dataclass(frozen=True, slots=True)
class CompetenceCase:
    """A §7.2 case: a generated problem and plan, and the noise seed its execution is perturbed with."""

    generated: Generated  # with its §7.2 bounds applied
    variant: str
    noise_seed: int
    first_partial: int  # the first step at which the noisy execution finds the plan partially valid
    bounds: dict[int, float] = field(default_factory=dict)  # goal index -> its §7.2 bound

    @property
    def case_id(self) -> str:
        g = self.generated
        middle = f"-{self.variant}" if self.variant else ""
        return f"{g.domain}{middle}-n{g.size}-s{g.seed}"


def noise_spec(domain: str, level: float) -> str:
    return NOISE[domain].format(level=f"{level:g}")


def competence_cases(
    domain: str, *, smoke: bool = False, limit: int | None = None, suite: str = "slack"
) -> list[CompetenceCase]:
    """The §7.2 test set of ``domain``: generated cases with §7.2 slack and a noise seed each (cached).

    The problems and plans are ``flexrr.generate``'s (App. B), taken per size
    as :data:`flexrr.generate.COMPETENCE_GROUPS` says, with the bounds of the
    goals on noised fluents re-drawn by :func:`flexrr.experiment.slack.with_slack`:
    a known reconfiguration (the *witness*) meets every goal with
    :data:`~flexrr.experiment.slack.SLACK_SIGMAS` standard deviations of the
    run-time noise to spare, and the plan misses at least one — it is
    **partially valid at step 0**, as App. B.1 says part of the thesis' cases
    were. (Session 2's suite kept the generators' bounds, drawn between the
    plan and a barely better witness: once the noise had eaten that gap no
    repair of any kind existed, half of FLEX-RR's failures in a full run.)

    During execution the simulator perturbs every change to the time and
    resource fluents by two-sided Gaussian noise (:data:`NOISE`,
    :data:`NOISE_LEVEL`). The noise seed of a case is the first in
    0 … :data:`NOISE_SEEDS`-1 under which the noisy execution of the plan as
    it is (no repair), predicted from the observed state before every step,
    is partially valid at least once and never invalid — §7.2's condition. A
    candidate that cannot get slack bounds or a noise seed is passed over for
    the next seed of its size.

    ``smoke`` (or ``limit``) keeps a few cases per group, from sizes spread
    over the group's. ``suite="tight"`` keeps the generators' own bounds
    (no slack for the noise: the earlier suite, where no repair may exist
    once the noise has eaten the gap); its noise seed is chosen the same way.
    """
    from flexrr.generate import COMPETENCE_GROUPS

    count = SMOKE_CASES["competence"] if smoke else None
    if limit is not None:
        count = limit if count is None else min(count, limit)
    cache = _Cache(_cache_file(domain, suite), suite)
    out: list[CompetenceCase] = []
    for group in COMPETENCE_GROUPS[domain]:
        sizes = spread(group.sizes, count)
        per_size = group.per_size if count is None else min(group.per_size, -(-count // len(sizes)))

        def accept(g: Generated, variant: str = group.variant) -> Generated | None:
            case = cache.case(g, variant)
            if case is not None:
                out.append(case)
            return None if case is None else case.generated

        taken = len(out)
        for size in sizes:
            group.cases(domain, size, per_size, accept)
        if count is not None:
            del out[taken + count :]
    cache.save()
    return out


class _Cache:
    """Case name → its §7.2 bounds and noise seed (or ``None``: passed over), in a JSON file."""

    def __init__(self, path: Path | None, suite: str = "slack") -> None:
        self.path = path
        self.suite = suite
        self.known: dict[str, Any] = {}
        self.changed = False
        if path is not None and path.is_file():
            try:
                self.known = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                self.known = {}

    def case(self, g: Generated, variant: str) -> CompetenceCase | None:
        from flexrr.experiment.slack import apply_bounds

        if g.name not in self.known:
            self.known[g.name] = _prepare(g) if self.suite == "slack" else _prepare_tight(g)
            self.changed = True
        entry = self.known[g.name]
        if entry is None:
            return None
        bounds = {int(i): float(b) for i, b in entry["bounds"].items()}
        return CompetenceCase(
            apply_bounds(g, bounds), variant, int(entry["noise_seed"]), int(entry["first_partial"]), bounds
        )

    def save(self) -> None:
        if not self.changed or self.path is None:
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp = self.path.with_suffix(f".tmp{os.getpid()}")
            tmp.write_text(json.dumps(self.known, sort_keys=True), encoding="utf-8")
            tmp.replace(self.path)
        except OSError as exc:  # a cache that cannot be written only costs time
            log.info("cannot write %s: %s", self.path, exc)


def _prepare(g: Generated) -> dict[str, Any] | None:
    """A candidate's §7.2 bounds and noise seed, or ``None`` when it gets no slack bounds or no seed."""
    from flexrr.experiment.slack import with_slack

    slack = with_slack(g, noised_fluents(g.domain), NOISE_LEVEL)
    if slack is None:
        log.info("%s: no witness with slack, or the plan is valid with it", g.name)
        return None
    found = choose_noise_seed(slack.generated, noise_spec(g.domain, NOISE_LEVEL))
    if found is None:
        log.info("%s: no noise seed in 0..%d makes it partially valid and never invalid", g.name, NOISE_SEEDS)
        return None
    return {
        "bounds": {str(i): b for i, b in sorted(slack.bounds.items())},
        "noise_seed": found[0],
        "first_partial": found[1],
    }


def _prepare_tight(g: Generated) -> dict[str, Any] | None:
    """A candidate of the tight suite: its own bounds and a noise seed, or ``None`` without a seed."""
    found = choose_noise_seed(g, noise_spec(g.domain, NOISE_LEVEL))
    if found is None:
        log.info("%s: no noise seed in 0..%d makes it partially valid and never invalid", g.name, NOISE_SEEDS)
        return None
    return {"bounds": {}, "noise_seed": found[0], "first_partial": found[1]}


def noised_fluents(domain: str) -> list[str]:
    """The fluents the §7.2 noise of ``domain`` perturbs (function names)."""
    return [part.split(":", 1)[0] for part in NOISE[domain].split(",")]


def cache_dir() -> Path | None:
    """Where suites and plans are cached: ``$FLEXRR_CACHE``, else ``$XDG_CACHE_HOME/flexrr`` (``~/.cache``)."""
    explicit = os.environ.get("FLEXRR_CACHE")
    if explicit is not None:
        return Path(explicit) if explicit else None
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "flexrr"


def _cache_file(domain: str, suite: str = "slack") -> Path | None:
    """The noise-seed cache of ``domain``, keyed by everything the seed choice depends on."""
    folder = cache_dir()
    if folder is None:
        return None
    key = _source_hash(
        [
            "generate",
            "experiment/slack.py",
            "recon",
            "supervise/noise.py",
            "supervise/environment.py",
            "simulate",
            "task",
            "lang",
        ],
        extra=f"{domain}|{noise_spec(domain, NOISE_LEVEL)}|{NOISE_SEEDS}",
    )
    tail = "" if suite == "slack" else f"-{suite}"
    return folder / f"competence-{domain}{tail}-{key}.json"


def _source_hash(parts: list[str], extra: str) -> str:
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256(extra.encode())
    for part in parts:
        path = root / part
        files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
        for f in files:
            digest.update(f.relative_to(root).as_posix().encode())
            digest.update(f.read_bytes())
    return digest.hexdigest()[:16]


def choose_noise_seed(generated: Generated, spec: str) -> tuple[int, int] | None:
    """The first seed under which the noisy, unrepaired execution is partially valid at least once and never invalid.

    Returns (seed, first step found partially valid), or ``None``. The
    execution stops at the first step whose numeric precondition fails in
    the simulated world (the plan is not invalid there: it could be
    reconfigured, which is what the campaign's configurations then do).
    """
    from flexrr.simulate.predict import Status, predict
    from flexrr.supervise.environment import ExecutionError, SimulatedEnvironment, bind_observation
    from flexrr.supervise.noise import parse_noise

    task, plan = load_generated(generated)
    noise = parse_noise(spec)
    for seed in range(NOISE_SEEDS):
        env = SimulatedEnvironment(task, noise, seed=seed)
        first: int | None = None
        invalid = False
        for i in range(len(plan) + 1):
            now_task, state = bind_observation(task, env.observe())
            status = predict(now_task, plan, state, i).status
            if status is Status.INVALID:
                invalid = True
                break
            if status is Status.PARTIALLY_VALID and first is None:
                first = i
            if i == len(plan):
                break
            try:
                env.execute(plan[i])
            except ExecutionError:
                break
        if first is not None and not invalid:
            return seed, first
    return None


def load_generated(generated: Generated) -> tuple[Task, Plan]:
    """Ground a generated problem on its shipped domain and bind its plan: (task, plan)."""
    loaded = load_text(generated.domain, generated.problem_text, generated.plan_text, generated.name)
    assert loaded.plan is not None
    return loaded.task, loaded.plan


def competence_jobs(selection: Selection) -> list[Job]:
    """§7.2: every case × FLEX-RR, FLEX-R, FLEX-REPLAN, with the §7.1 budgets scaled."""
    scale = selection.scale
    budgets = {
        "flex-rr": (RECON_BUDGET_S * scale, REPLAN_BUDGET_S * scale),
        "flex-r": (RECON_BUDGET_S * scale, 0.0),
        "flex-replan": (0.0, FLEX_REPLAN_BUDGET_S * scale),
    }
    jobs = []
    for domain in domains_of("competence", selection.domains):
        suite = selection.suite
        for case in competence_cases(domain, smoke=selection.smoke, limit=selection.limit, suite=suite):
            g = case.generated
            for config in COMPETENCE_CONFIGS:
                recon, replan = budgets[config]
                params = CompetenceParams(
                    hard=g.hard,
                    noise=noise_spec(domain, NOISE_LEVEL),
                    recon_budget_s=recon,
                    replan_budget_s=replan,
                    first_partial=case.first_partial,
                    bounds=tuple(sorted(case.bounds.items())),
                    suite=suite,
                )
                jobs.append(
                    Job(
                        stored_campaign("competence", suite),
                        selection.smoke,
                        case.case_id,
                        config,
                        domain,
                        case.variant,
                        limit_for(recon + replan),
                        g.size,
                        g.seed,
                        case.noise_seed,
                        NOISE_LEVEL,
                        g.plan_length,
                        params=params,
                    )
                )
    return jobs


# ---------------------------------------------------------------------------------------- §7.3 / §7.4


def scaling_jobs(selection: Selection, *, optimise: bool) -> list[Job]:
    """§7.3 (§7.4 with ``optimise``): one ReCon call from step 0 per case and backend (FLEX-R).

    The suites are ``flexrr.generate.scaling_suite``'s (App. B): every plan
    is partially valid at step 0, so ReCon solves a DMAP over the whole plan,
    with the fewest changed modalities asked for (§7.3) or minimising
    :data:`OBJECTIVE` (§7.4). The noise of §7.3 is the generators'
    strictness (App. B.1); no execution is simulated.
    """
    campaign = "optimise" if optimise else "scaling"
    budget = SCALING_BUDGET_S * selection.scale
    count = SMOKE_CASES[campaign] if selection.smoke else None
    if selection.limit is not None:
        count = selection.limit if count is None else min(count, selection.limit)
    jobs = []
    for domain in domains_of(campaign, selection.domains):
        for g in spread(scaling_suite(domain), count):
            for backend in SCALING_BACKENDS:
                params = ScalingParams(backend, budget, OBJECTIVE[domain] if optimise else None)
                jobs.append(
                    Job(
                        campaign,
                        selection.smoke,
                        g.name,
                        backend,
                        domain,
                        "",
                        limit_for(budget),
                        g.size,
                        g.seed,
                        None,
                        None,
                        g.plan_length,
                        params=params,
                    )
                )
    return jobs


def scaling_generated(job: Job) -> Generated:
    assert job.size is not None and job.seed is not None
    return generate(job.domain, job.size, job.seed)


# ---------------------------------------------------------------------------------------- §8.5


def kernel_case_id(variant: str, problem: int, level: float) -> str:
    return f"zeno-{variant}-p{problem:02d}-l{level:g}"


def kernel_jobs(selection: Selection) -> list[Job]:
    """§8.5: the 7 hardest IPC-2002 ZenoTravel problems × 5 fuel-noise levels, normal and hard domain.

    Each job finds the original plan (cached across jobs, not timed), runs it
    with extra fuel burnt by every flight until the kernels say it is not
    valid, and repairs there by kernel replanning (``kernel``: the thesis;
    ``kernel+``: with the bounded price, :func:`flexrr.kernel.replan.bounded`) or replanning
    from scratch (``scratch``), as ``bench/kernel_replanning.py`` does.
    """
    domains_of("kernel-replanning", selection.domains)
    scale = selection.scale
    problems: tuple[int, ...]
    levels: tuple[float, ...]
    if selection.smoke:
        problems, levels = (14, 15), (0.25, 1.00)
    else:
        problems, levels = KERNEL_PROBLEMS, KERNEL_LEVELS
    cases = [(v, p, level) for v in KERNEL_VARIANTS for p in problems for level in levels]
    if selection.limit is not None:
        cases = [c for v in KERNEL_VARIANTS for c in spread([c for c in cases if c[0] == v], selection.limit)]
    budgets = {
        "kernel": (KERNEL_PATCH_BUDGET_S * scale, KERNEL_SCRATCH_BUDGET_S * scale),
        "kernel+": (KERNEL_PATCH_BUDGET_S * scale, KERNEL_SCRATCH_BUDGET_S * scale),
        "scratch": (0.0, KERNEL_SCRATCH_BUDGET_S * scale),
    }
    plan_budget = KERNEL_PLAN_BUDGET_S * max(scale, 0.2)
    jobs = []
    for variant, problem, level in cases:
        for config in KERNEL_CONFIGS:
            patch, scratch = budgets[config]
            params = KernelParams(
                problem=problem,
                # a --benchmarks folder travels with the job (None: the problems shipped with flexrr)
                benchmarks=selection.benchmarks,
                patch_budget_s=patch,
                scratch_budget_s=scratch,
                plan_budget_s=plan_budget,
            )
            jobs.append(
                Job(
                    "kernel-replanning",
                    selection.smoke,
                    kernel_case_id(variant, problem, level),
                    config,
                    "zenotravel",
                    variant,
                    limit_for(patch + scratch + plan_budget),
                    problem,
                    None,
                    None,
                    level,
                    None,
                    params=params,
                )
            )
    return jobs
