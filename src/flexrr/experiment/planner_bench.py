"""The planner benchmark as a campaign: flexrr's built-in numeric planner vs ENHSP, same problems, same budget.

``bench/planner.py`` is the script over it. Problems: IPC-2002 numeric
zenotravel, driverlog, driverlog-hard and rovers p01-p20 (their texts read
by the script), default budget 60 s; generated problems of the §7.2 sizes
(ZenoTravel 4-13 passengers, DriverLog 5-30 locations, Rover 5-50 sites
medium and with the hard-case constraints) on the shipped MMA domains,
default budget 10 s.

Planners: ``builtin`` (lazy GBFS, h_FF, helpful actions); ``enhsp``
(ENHSP's jar from ``up-enhsp``, run directly, with Unified Planning's
default ``-h hadd -s gbfs``); ``enhsp-sat-hadd`` and ``enhsp-sat-hmrph`` (ENHSP's own
``-planner`` presets, :data:`flexrr.plan.external.ENHSP_PRESETS`); ``enhsp-dap`` (``-dap``: AIBR preprocessing off; with
it on, this ENHSP build declares every IPC-2002 driverlog-hard problem
unsolvable although valid plans exist); ``enhsp-ha`` (``-ha true -dap``:
ENHSP *prunes* to helpful actions, an incomplete search).

A job is one (problem, planner), run by :func:`planner_job` in a worker
process of :mod:`flexrr.experiment.runner`, killed with its whole process
tree (ENHSP's JVM included) at budget + grace + :data:`LOAD_MARGIN_S`; its
row is stored as it ends, so a run on the same ``--db`` resumes. A run is
solved when the planner says so within the budget *and* its plan, replayed
with flexrr's predictor from the initial state, is valid. Times are wall
time around ``planner.solve()`` after parsing and grounding; for ENHSP that
includes writing the flattened task and the JVM's start-up (its jar runs
directly, :class:`flexrr.plan.external.EnhspPlanner`).

The IPC-2023 numeric track (``--domains ipc2023``): the level-2 domains of
a checkout of the public dataset (:func:`dataset_domains`), and the three
copies in the benchmark root (``--benchmarks``), whose rows are the dataset's runs
when the files are the same (:func:`mark_duplicates`). With two or more
ENHSP configurations the summary has their per-problem best,
:data:`PORTFOLIO`, and :func:`flexrr.experiment.planner_report.ipc2023_checks`
the issue's targets.

IPC-2002 zenotravel declares ``(either person aircraft)``, which neither
UP's PDDL reader nor ENHSP's parser accepts; unless ``keep_either``, every
``(either A B)`` becomes a new type ``A-or-B`` (:func:`without_either`), for
both planners.
"""

from __future__ import annotations

import re
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from flexrr.experiment.campaign import Runner, run_campaign
from flexrr.experiment.cases import Job, Selection
from flexrr.experiment.params import PlannerParams
from flexrr.experiment.row import ErrorStats, PlannerStats, RowOutcome, RunRow
from flexrr.experiment.store import Store
from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.lang.planfile import parse_plan_text
from flexrr.plan.external import ENHSP_DEFAULT_PARAMS, ENHSP_PRESETS, EnhspPlanner, enhsp_available
from flexrr.plan.planner import PlanStatus
from flexrr.plan.registry import make_planner
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import bind_plan, plan_text

CAMPAIGN = "planner"
IPC_DOMAINS = ("zenotravel-numeric", "driverlog-numeric", "driverlog-hard-numeric", "rovers-numeric")
#: The domains the issue's target names (built-in coverage at least ENHSP's within 60 s).
TARGET_IPC = ("zenotravel-numeric", "driverlog-numeric", "rovers-numeric")

#: The IPC-2023 numeric domains of the benchmark root, ``--benchmarks`` (p01-p20, same layout as the IPC-2002 ones).
IPC2023_SHARED = ("counters-ipc2023", "farmland-ipc2023", "sailing-ipc2023")
#: The public IPC-2023 numeric dataset: ``<domain>/domain.pddl`` and ``<domain>/instances/pfileN.pddl``.
IPC2023_SUITE = "ipc2023"
IPC2023_URL = "https://github.com/ipc2023-numeric/ipc2023-dataset"
IPC2023_HOWTO = f"get it with: git clone {IPC2023_URL}"
#: What puts a domain outside PDDL 2.1 level 2 (durative actions are level 3, processes and events PDDL+).
_NOT_LEVEL2 = re.compile(r"\(\s*:(durative-action|process|event)\b", re.IGNORECASE)
_PFILE = re.compile(r"pfile(\d+)\.pddl")

#: Generated sets: name -> (generator domain, sizes, hard). Sizes as §7.2 describes them.
GEN_SETS: dict[str, tuple[str, tuple[int, ...], bool]] = {
    "gen-zenotravel": ("zenotravel", tuple(range(4, 14)), False),
    "gen-driverlog": ("driverlog", (5, 10, 15, 20, 25, 30), False),
    "gen-rover": ("rover", tuple(range(5, 51, 5)), False),
    "gen-rover-hard": ("rover", tuple(range(5, 51, 5)), True),
}
SMOKE_GEN_SIZE = {"gen-zenotravel": 4, "gen-driverlog": 5, "gen-rover": 5, "gen-rover-hard": 5}

ENHSP_HA_PARAMS = "-h hadd -s gbfs -ha true -dap"
ENHSP_DAP_PARAMS = "-h hadd -s gbfs -dap"
ENHSP_PARAMS = {
    "enhsp-ha": ENHSP_HA_PARAMS,
    "enhsp-dap": ENHSP_DAP_PARAMS,
    **{f"enhsp-{preset}": f"-planner {preset}" for preset in ENHSP_PRESETS},
}
PLANNERS = ("builtin", "enhsp", "enhsp-ha", "enhsp-dap", *(f"enhsp-{p}" for p in ENHSP_PRESETS))
#: The virtual portfolio: per problem, the best of the ENHSP configurations run (solved if one solved it,
#: its time and plan those of the fastest that did).
PORTFOLIO = "enhsp-best"
LOAD_MARGIN_S = 60.0  # parsing + grounding in the worker: a job is killed at budget + grace + this
TIME_FLOOR_S = 1e-3  # times below this count as this in ratios


# --------------------------------------------------------------------------- problems


@dataclass
class Case:
    """One problem: where it comes from, its texts and its budget."""

    group: str  # "ipc2002" | "generated"
    domain: str  # IPC folder or generated set name
    problem: str
    domain_text: str
    problem_text: str
    budget: float
    meta: CaseMeta = field(default_factory=lambda: CaseMeta())


@dataclass(frozen=True, slots=True)
class CaseMeta:
    """What is known of a problem beyond its texts: the ``either`` types rewritten (IPC), or its generator's
    size, seed and plan and whether it is known solvable (:func:`_reference`; generated)."""

    either_rewritten_to: tuple[str, ...] = ()
    size: int | None = None
    seed: int | None = None
    hard: bool | None = None
    generator_plan_length: int | None = None
    reference: str | None = None
    file: str | None = None  # IPC-2023 dataset: <domain>/instances/pfileN.pddl
    same_as: str | None = None  # the case_id of an earlier case with the same texts (its runs are this one's)

    def as_json(self) -> dict[str, object]:
        """The keys the problem has (none for an IPC problem without ``either``)."""
        doc: dict[str, object] = (
            {"either_rewritten_to": list(self.either_rewritten_to)} if self.either_rewritten_to else {}
        )
        if self.size is not None:
            doc.update(
                size=self.size,
                seed=self.seed,
                hard=self.hard,
                generator_plan_length=self.generator_plan_length,
                reference=self.reference,
            )
        doc.update({k: v for k, v in (("file", self.file), ("same_as", self.same_as)) if v is not None})
        return doc


_EITHER = re.compile(r"\(\s*either\s+([^()]*?)\s*\)", re.IGNORECASE)


def without_either(text: str) -> tuple[str, list[str]]:
    """Replace each ``(either A B ...)`` by a new type ``A-or-B-...`` declared under their common parent.

    Returns the new text and the new type names (empty when there was no ``either``).
    Raises ValueError when the members have different parents.
    """
    groups: list[tuple[str, ...]] = []
    for match in _EITHER.finditer(text):
        members = tuple(match.group(1).lower().split())
        if members not in groups:
            groups.append(members)
    if not groups:
        return text, []
    start = re.search(r"\(\s*:types\b", text, re.IGNORECASE)
    if start is None:
        raise ValueError("(either ...) in a domain without :types")
    end = text.index(")", start.end())
    tokens = text[start.end() : end].lower().split()
    parent: dict[str, str] = {}
    pending: list[str] = []
    i = 0
    while i < len(tokens):
        if tokens[i] == "-":
            for name in pending:
                parent[name] = tokens[i + 1]
            pending = []
            i += 2
        else:
            pending.append(tokens[i])
            i += 1
    for name in pending:
        parent[name] = "object"
    names: list[str] = []
    for members in groups:
        parents = {parent.get(m, "object") for m in members}
        if len(parents) != 1:
            raise ValueError(
                f"(either {' '.join(members)}): members with different parents {sorted(parents)}"
            )
        new = "-or-".join(members)
        parent[new] = parents.pop()
        for m in members:
            parent[m] = new
        names.append(new)
    # parents before children
    ordered: list[str] = []
    roots = set(parent.values()) - set(parent)  # "object", and any parent declared without one
    frontier = ["object", *sorted(roots - {"object"})]
    while frontier:
        nxt = [t for t in parent if parent[t] in frontier and t not in ordered]
        ordered.extend(nxt)
        frontier = nxt
    decl = " ".join(f"{t} - {parent[t]}" for t in ordered)
    body = text[: start.end()] + " " + decl + text[end:]
    return _EITHER.sub(lambda m: "-or-".join(m.group(1).lower().split()), body), names


def problem_sets(names: Sequence[str]) -> tuple[list[str], list[str]]:
    """The IPC folders and generated sets that ``names`` (sets, ``ipc``, ``generated``) select, in order."""
    ipc: list[str] = []
    gen: list[str] = []
    for name in names:
        if name == "ipc" or name in IPC_DOMAINS or name in IPC2023_SHARED:
            ipc.extend(IPC_DOMAINS if name == "ipc" else (name,))
        elif name == "generated" or name in GEN_SETS:
            gen.extend(GEN_SETS if name == "generated" else (name,))
        else:
            known = ", ".join([*IPC_DOMAINS, *IPC2023_SHARED, *GEN_SETS])
            raise ValueError(f"unknown problem set '{name}' (known: {known}, ipc, generated)")
    return list(dict.fromkeys(ipc)), list(dict.fromkeys(gen))


def parse_problems(spec: str) -> list[int]:
    """``p01-p10``, ``1-5,7``, ``p03`` → problem numbers."""
    out: list[int] = []
    for part in spec.split(","):
        part = part.strip().lower()
        if not part:
            continue
        if "-" in part:
            lo, hi = part.split("-", 1)
            out.extend(range(int(lo.lstrip("p")), int(hi.lstrip("p")) + 1))
        else:
            out.append(int(part.lstrip("p")))
    return out


def ipc_cases(
    root: Path, domains: Sequence[str], numbers: Sequence[int], budget: float, keep_either: bool
) -> list[Case]:
    """The IPC-2002 (and shipped IPC-2023) problems ``root/<domain>/pNN.pddl`` of ``numbers``."""
    cases: list[Case] = []
    for name in domains:
        group = IPC2023_SUITE if name in IPC2023_SHARED else "ipc2002"
        folder = root / name
        if not folder.is_dir():
            print(f"bench/planner.py: no folder {folder}, skipped", file=sys.stderr)
            continue
        domain_text = (folder / "domain.pddl").read_text()
        rewritten: list[str] = []
        if not keep_either:
            domain_text, rewritten = without_either(domain_text)
        for n in numbers:
            path = folder / f"p{n:02d}.pddl"
            if path.is_file():
                meta = CaseMeta(either_rewritten_to=tuple(rewritten))
                cases.append(Case(group, name, path.stem, domain_text, path.read_text(), budget, meta))
    return cases


def dataset_selection(names: Sequence[str]) -> tuple[list[str], tuple[str, ...] | None]:
    """Split the IPC-2023 dataset's names out of ``names``.

    ``ipc2023`` selects every level-2 domain of the dataset and the shipped
    :data:`IPC2023_SHARED`; ``ipc2023:NAME`` one domain of the dataset. Returns the
    other names (the shipped domains added) and the dataset's domains (empty: all;
    None: the dataset is not wanted).
    """
    rest: list[str] = []
    chosen: list[str] = []
    wanted = False
    for name in names:
        if name == IPC2023_SUITE:
            wanted = True
            rest.extend(IPC2023_SHARED)
        elif name.startswith(IPC2023_SUITE + ":"):
            wanted = True
            chosen.append(name.split(":", 1)[1])
        else:
            rest.append(name)
    all_of_it = IPC2023_SUITE in names
    return list(dict.fromkeys(rest)), (() if all_of_it else tuple(chosen)) if wanted else None


@dataclass(frozen=True)
class DatasetDomain:
    """One domain folder of the IPC-2023 dataset: its problems in number order; why it is left out, if it is."""

    name: str
    domain: Path
    problems: tuple[tuple[int, Path], ...]
    excluded: str = ""  # "" when the domain is PDDL 2.1 level 2


def _level2_violations(text: str) -> list[str]:
    bare = re.sub(r";[^\n]*", "", text)
    return sorted({f":{m.group(1).lower()}" for m in _NOT_LEVEL2.finditer(bare)})


def dataset_domains(root: Path) -> list[DatasetDomain]:
    """The domains of an IPC-2023 dataset checkout at ``root``, each marked level 2 or not (and why).

    Raises ValueError (saying how to get the dataset) when ``root`` holds none.
    """
    if not root.is_dir():
        raise ValueError(f"{root}: no such directory ({IPC2023_HOWTO})")
    found: list[DatasetDomain] = []
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        domain = folder / "domain.pddl"
        instances = folder / "instances"
        if not domain.is_file() or not instances.is_dir():
            continue
        numbered = [(int(m.group(1)), f) for f in instances.iterdir() if (m := _PFILE.fullmatch(f.name))]
        bad = _level2_violations(domain.read_text(errors="replace"))
        why = f"not PDDL 2.1 level 2: {', '.join(bad)}" if bad else ""
        found.append(DatasetDomain(folder.name, domain, tuple(sorted(numbered)), why))
    if not found:
        raise ValueError(
            f"{root}: no <domain>/domain.pddl with <domain>/instances/pfileN.pddl ({IPC2023_HOWTO})"
        )
    return found


def dataset_cases(
    domains: Sequence[DatasetDomain], names: Sequence[str], numbers: Sequence[int], budget: float
) -> list[Case]:
    """The problems ``numbers`` of the level-2 ``domains`` (those named in ``names``; all when it is empty).

    Raises ValueError for a name the dataset does not have or that is not level 2.
    """
    by_name = {d.name: d for d in domains}
    for name in names:
        if name not in by_name:
            raise ValueError(f"the IPC-2023 dataset has no domain '{name}' (it has: {', '.join(by_name)})")
        if by_name[name].excluded:
            raise ValueError(f"IPC-2023 domain '{name}' is {by_name[name].excluded}")
    cases: list[Case] = []
    for d in domains:
        if d.excluded or (names and d.name not in names):
            continue
        text = d.domain.read_text()
        files = dict(d.problems)
        for n in numbers:
            if n in files:
                meta = CaseMeta(file=f"{d.name}/instances/{files[n].name}")
                cases.append(
                    Case(IPC2023_SUITE, d.name, f"p{n:02d}", text, files[n].read_text(), budget, meta)
                )
    return cases


def mark_duplicates(cases: Sequence[Case]) -> list[Case]:
    """``cases``, a case with the same domain and problem text as an earlier one marked ``same_as`` it.

    The shipped IPC-2023 domains are copies of the dataset's: their rows are the
    dataset's runs (:func:`with_duplicates`), not new ones.
    """
    first: dict[tuple[str, str, float], Case] = {}
    out: list[Case] = []
    for c in cases:
        key = (c.domain_text, c.problem_text, c.budget)
        if key in first and first[key].domain != c.domain:
            c = replace(c, meta=replace(c.meta, same_as=case_id(first[key])))
        else:
            first.setdefault(key, c)
        out.append(c)
    return out


def with_duplicates(runs: Sequence[Run], cases: Sequence[Case]) -> list[Run]:
    """``runs``, and for each case marked ``same_as`` the runs of the case it copies, under its own name."""
    by_case: dict[str, list[Run]] = {}
    for r in runs:
        by_case.setdefault(f"{r.domain}/{r.problem}@{r.budget:g}s", []).append(r)
    out = list(runs)
    for c in cases:
        if same := c.meta.same_as:
            out += [replace(r, domain=c.domain, problem=c.problem) for r in by_case.get(same, [])]
    return out


def complete(
    cases: Sequence[Case], runs: Sequence[Run], planners: Sequence[str]
) -> tuple[list[Case], list[str]]:
    """The cases every planner has a run of, and the names of the others.

    A case lacks a run when another process sharing the store holds its
    claim, or its row was removed while this run was going: the report
    leaves it out rather than compare planners on different problems.
    """
    have = {(r.domain, r.problem, r.planner) for r in runs}
    whole = [all((c.domain, c.problem, p) in have for p in planners) for c in cases]
    kept = [c for c, ok in zip(cases, whole, strict=True) if ok]
    return kept, [f"{c.domain}/{c.problem}" for c, ok in zip(cases, whole, strict=True) if not ok]


def generated_cases(
    sets: Sequence[str], seeds: int, budget: float, smoke: bool
) -> tuple[list[Case], str | None]:
    """Generated problems, or none and why (flexrr.generate missing or failing)."""
    if not sets:
        return [], None
    try:
        from flexrr.domains import resolve_domain
        from flexrr.generate import generate
    except Exception as exc:  # the package may be missing or half-written
        return (
            [],
            f"flexrr.generate does not import ({type(exc).__name__}: {exc}); generated problems skipped",
        )
    cases: list[Case] = []
    texts: dict[str, str] = {}
    try:
        for name in sets:
            domain, sizes, hard = GEN_SETS[name]
            if smoke:
                sizes, seed_range = (SMOKE_GEN_SIZE[name],), range(1)
            else:
                seed_range = range(seeds)
            for size in sizes:
                for seed in seed_range:
                    g = generate(domain, size, seed, hard=hard)
                    if g.domain not in texts:
                        texts[g.domain] = Path(resolve_domain(g.domain)).read_text()
                    meta = CaseMeta(
                        size=size,
                        seed=seed,
                        hard=hard,
                        generator_plan_length=g.plan_length,
                        reference=_reference(texts[g.domain], g.problem_text, g.plan_text, g.witness_text),
                    )
                    cases.append(
                        Case("generated", name, g.name, texts[g.domain], g.problem_text, budget, meta)
                    )
    except Exception as exc:
        return [], f"flexrr.generate failed ({type(exc).__name__}: {exc}); generated problems skipped"
    return cases, None


def _reference(domain_text: str, problem_text: str, plan: str, witness: str | None) -> str:
    """Whether the problem is known solvable, and by what.

    ``plan-valid`` / ``witness-valid``: the generator's plan or its witness is
    valid from the start; ``recon-valid``: ReCon (exact) finds modalities for
    the generator's plan from step 0 (the plan itself, for the rover, is
    partially valid by construction); ``unknown``: none of these.
    """
    from flexrr.recon.reconfigure import reconfigure
    from flexrr.recon.result import Answer

    domain = domain_from_text(domain_text)
    task = ground(domain, problem_from_text(problem_text, domain))
    for label, text in (("plan-valid", plan), ("witness-valid", witness)):
        if text is not None and predict(task, bind_plan(task, parse_plan_text(text)), task.init).valid:
            return label
    steps = bind_plan(task, parse_plan_text(plan))
    answer = reconfigure(task, steps, 0, task.init, backend="auto", timeout_s=30, minimal_change=False)
    if answer.status is Answer.RECONFIGURED:
        return "recon-valid"
    return "unknown"


# --------------------------------------------------------------------------- planners and one job


def build_planner(name: str) -> Any:
    """The planner named ``name``: ENHSP with the options of :data:`ENHSP_PARAMS`, else from the registry."""
    if name in ENHSP_PARAMS:
        return EnhspPlanner(params=ENHSP_PARAMS[name], name=name)
    return make_planner(name)


def planner_job(job: Job) -> RunRow:
    """Parse, ground, solve with the job's planner, replay the plan: the job's row (times in ``stats``)."""
    p = job.params_as(PlannerParams)
    try:
        domain = domain_from_text(p.domain_text, f"{job.domain}/domain.pddl")
        task = ground(domain, problem_from_text(p.problem_text, domain, f"{job.domain}/{p.problem}"))
        planner = build_planner(job.config)
        t0 = time.perf_counter()
        result = planner.solve(task, task.init, task.goal, p.budget)
        wall = time.perf_counter() - t0
    except Exception as exc:
        lines = traceback.format_exception_only(type(exc), exc)
        detail = lines[-1].strip()[:500]
        error = ErrorStats(traceback.format_exc()[-3000:], "error", detail)
        return replace(job.row(RowOutcome.ERROR, detail), stats=error)
    out = PlannerStats(
        status=result.status.value,
        time_s=wall,
        planner_time_s=result.time_s,
        expanded=result.expanded,
        detail=result.detail,
        length=len(result.plan),
        valid=None,
        failure="",
        plan="",
    )
    if result.status is PlanStatus.SOLVED:
        prediction = predict(task, result.plan, task.init)
        out = replace(
            out,
            valid=prediction.status is Status.VALID,
            prediction=prediction.status.value,
            failure="" if prediction.failure is None else prediction.failure.describe(),
            plan=plan_text(result.plan),
        )
    outcome = _outcome(out, p.budget)
    return replace(job.row(outcome), cpu_s=wall, final_length=len(result.plan), stats=out)


def _outcome(raw: PlannerStats, budget: float) -> RowOutcome:
    if raw.status == "solved":
        if not raw.valid:
            return RowOutcome.INVALID
        return RowOutcome.SOLVED if raw.time_s <= budget else RowOutcome.OVER_BUDGET
    return RowOutcome(raw.status)  # unsolvable | timeout


def case_id(case: Case) -> str:
    """A case's key in the store: its problem set, name and budget."""
    return f"{case.domain}/{case.problem}@{case.budget:g}s"


def planner_jobs(cases: Sequence[Case], planners: Sequence[str], grace: float, smoke: bool) -> list[Job]:
    """One job per (case, planner), in problem order."""
    return [
        Job(
            CAMPAIGN,
            smoke,
            case_id(c),
            planner,
            c.domain,
            c.group,
            c.budget + grace + LOAD_MARGIN_S,
            size=c.meta.size,
            seed=c.meta.seed,
            params=PlannerParams(c.problem, c.budget, c.domain_text, c.problem_text),
        )
        for c in cases
        for planner in planners
    ]


# --------------------------------------------------------------------------- the campaign


@dataclass
class Run:
    domain: str
    problem: str
    planner: str
    outcome: str  # solved | invalid | unsolvable | timeout | over-budget | killed | error
    time_s: float | None
    length: int | None
    budget: float
    #: What the planner job recorded; ``None`` when the job was killed or its worker lost (see ``reason``).
    stats: PlannerStats | ErrorStats | None = None
    reason: str = ""

    @property
    def solved(self) -> bool:
        return self.outcome == "solved"

    @property
    def status(self) -> str:
        """The planner's answer (a ``PlanStatus`` value), ``error``, or the outcome of a job that gave none."""
        if self.stats is None:
            return self.outcome
        return self.stats.status or ""

    @property
    def detail(self) -> str:
        if self.stats is None:
            return self.reason
        return self.stats.detail or ""

    @property
    def failure(self) -> str:
        """Why the predictor refutes the plan ("" when it does not, or there is none)."""
        return self.stats.failure if isinstance(self.stats, PlannerStats) else ""

    @property
    def prediction(self) -> str | None:
        return self.stats.prediction if isinstance(self.stats, PlannerStats) else None

    @property
    def plan(self) -> str:
        return self.stats.plan if isinstance(self.stats, PlannerStats) else ""

    @property
    def valid(self) -> bool | None:
        return self.stats.valid if isinstance(self.stats, PlannerStats) else None

    def raw_json(self) -> dict[str, object]:
        """What the job recorded, as the ``--json`` document's run has it (``status`` and ``detail`` at least)."""
        if self.stats is None:
            return {"status": self.outcome, "detail": self.reason}
        return self.stats.as_json()


def run_from_row(case: Case, row: RunRow) -> Run:
    """The :class:`Run` of a stored row; a row without stats was killed at its hard limit or lost its worker."""
    stats = row.stats if isinstance(row.stats, PlannerStats | ErrorStats) else None
    outcome = row.outcome.value
    if stats is None:
        outcome = "killed" if row.outcome is RowOutcome.TIMEOUT else outcome
    length = stats.length if isinstance(stats, PlannerStats) and stats.status == "solved" else None
    time_s = stats.time_s if isinstance(stats, PlannerStats) else row.wall_s
    return Run(
        case.domain, case.problem, row.config, outcome, time_s, length, case.budget, stats, row.reason or ""
    )


Progress = Callable[[RunRow, int, int], None]


def run_planners(
    cases: Sequence[Case],
    planners: Sequence[str],
    grace: float,
    store: Store,
    runner: Runner,
    smoke: bool = False,
    progress: Progress | None = None,
) -> list[Run]:
    """Run the jobs of ``cases`` × ``planners`` that ``store`` has no row of; every run, in problem order."""
    jobs = planner_jobs(cases, planners, grace, smoke)
    selection = Selection(smoke=smoke)
    run_campaign(CAMPAIGN, selection, store, runner, " ".join(sys.argv), progress, jobs=jobs)
    rows = {r.key: r for r in store.runs(CAMPAIGN, smoke)}
    return [
        run_from_row(c, rows[(case_id(c), p)]) for c in cases for p in planners if (case_id(c), p) in rows
    ]


def progress_line(cases: Sequence[Case]) -> Progress:
    """A progress callback printing one line per finished run on stderr."""
    by_id = {case_id(c): c for c in cases}

    def show(row: RunRow, done: int, total: int) -> None:
        run = run_from_row(by_id[row.case_id], row)
        shown = f"{run.time_s:7.2f}s" if run.time_s is not None else "      -"
        extra = f" len {run.length}" if run.length is not None else ""
        detail = run.failure or run.detail
        note = f"  [{detail}]" if run.outcome not in ("solved", "timeout") else ""
        print(
            f"[{done:4d}/{total}] {run.domain:24s} {run.problem:24s} {run.planner:9s} "
            f"{run.outcome:11s} {shown}{extra}{note}",
            file=sys.stderr,
            flush=True,
        )

    return show


def available(planners: Sequence[str]) -> tuple[list[str], list[str]]:
    """The planners that can run here, and notes on those that cannot and on ENHSP's parameters."""
    if unknown := [p for p in planners if p not in PLANNERS]:
        raise ValueError(f"unknown planner '{unknown[0]}' (known: {', '.join(PLANNERS)})")
    notes: list[str] = []
    kept = list(planners)
    missing = enhsp_available()
    if missing is not None and any(p.startswith("enhsp") for p in kept):
        notes.append(f"ENHSP skipped: {missing}")
        kept = [p for p in kept if not p.startswith("enhsp")]
    if "enhsp" in kept:
        notes.append(
            f"enhsp = ENHSP's jar run directly with UP's default parameters '{ENHSP_DEFAULT_PARAMS}'"
        )
    notes += [
        f"{name} = ENHSP's jar with '{params}'" for name, params in ENHSP_PARAMS.items() if name in kept
    ]
    return kept, notes
