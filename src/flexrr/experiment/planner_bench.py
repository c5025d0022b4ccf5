"""The planner benchmark as a campaign: flexrr's built-in numeric planner vs ENHSP, same problems, same budget.

``bench/planner.py`` is the script over it. Problems: IPC-2002 numeric
zenotravel, driverlog, driverlog-hard and rovers p01-p20 (their texts read
by the script), default budget 60 s; generated problems of the §7.2 sizes
(ZenoTravel 4-13 passengers, DriverLog 5-30 locations, Rover 5-50 sites
medium and with the hard-case constraints) on the shipped MMA domains,
default budget 10 s.

Planners: ``builtin`` (lazy GBFS, h_FF, helpful actions); ``enhsp``
(flexrr's adapter, ENHSP through Unified Planning with UP's default
``-h hadd -s gbfs``); ``enhsp-sat-hadd`` and ``enhsp-sat-hmrph`` (ENHSP's own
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
time around ``planner.solve()`` after parsing and grounding (and, for ENHSP,
after Unified Planning's imports: :func:`flexrr.plan.external.enhsp_warm_up`).

The IPC-2023 numeric track (``--domains ipc2023``): the level-2 domains of
a checkout of the public dataset (:func:`dataset_domains`), and the three
copies shipped in ../shared/benchmarks, whose rows are the dataset's runs
when the files are the same (:func:`mark_duplicates`). With two or more
ENHSP configurations the summary has their per-problem best,
:data:`PORTFOLIO`, and :func:`ipc2023_checks` the issue's targets.

IPC-2002 zenotravel declares ``(either person aircraft)``, which neither
UP's PDDL reader nor ENHSP's parser accepts; unless ``keep_either``, every
``(either A B)`` becomes a new type ``A-or-B`` (:func:`without_either`), for
both planners.
"""

from __future__ import annotations

import math
import os
import platform
import re
import statistics
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

from flexrr.experiment.campaign import Runner, run_campaign
from flexrr.experiment.cases import Job, Selection
from flexrr.experiment.store import Store
from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.lang.planfile import parse_plan_text
from flexrr.plan.external import ENHSP_PRESETS, EnhspPlanner, enhsp_available, enhsp_warm_up
from flexrr.plan.planner import PlanStatus
from flexrr.plan.registry import make_planner
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import bind_plan, plan_text

CAMPAIGN = "planner"
IPC_DOMAINS = ("zenotravel-numeric", "driverlog-numeric", "driverlog-hard-numeric", "rovers-numeric")
#: The domains the issue's target names (built-in coverage at least ENHSP's within 60 s).
TARGET_IPC = ("zenotravel-numeric", "driverlog-numeric", "rovers-numeric")
#: The IPC-2023 numeric domains shipped in ../shared/benchmarks (p01-p20, same layout as the IPC-2002 ones).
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
    meta: dict[str, Any] = field(default_factory=dict)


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
                meta = {"either_rewritten_to": rewritten} if rewritten else {}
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
                meta = {"file": f"{d.name}/instances/{files[n].name}"}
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
            c = Case(**{**asdict(c), "meta": {**c.meta, "same_as": case_id(first[key])}})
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
        if same := c.meta.get("same_as"):
            out += [
                Run(
                    c.domain,
                    c.problem,
                    r.planner,
                    r.outcome,
                    r.time_s,
                    r.length,
                    r.budget,
                    {**r.raw, "same_as": same},
                )
                for r in by_case.get(same, [])
            ]
    return out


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
                    meta = {
                        "size": size,
                        "seed": seed,
                        "hard": hard,
                        "generator_plan_length": g.plan_length,
                        "reference": _reference(texts[g.domain], g.problem_text, g.plan_text, g.witness_text),
                    }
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


def planner_job(job: Job) -> dict[str, Any]:
    """Parse, ground, solve with the job's planner, replay the plan: the job's row (times in ``stats``)."""
    p = job.params
    row = job.base_row()
    try:
        domain = domain_from_text(p["domain_text"], f"{job.domain}/domain.pddl")
        task = ground(domain, problem_from_text(p["problem_text"], domain, f"{job.domain}/{p['problem']}"))
        planner = build_planner(job.config)
        if isinstance(planner, EnhspPlanner):
            enhsp_warm_up()  # UP's imports are not ENHSP's planning time (a fresh worker would pay them)
        t0 = time.perf_counter()
        result = planner.solve(task, task.init, task.goal, float(p["budget"]))
        wall = time.perf_counter() - t0
    except Exception as exc:
        lines = traceback.format_exception_only(type(exc), exc)
        detail = lines[-1].strip()[:500]
        stats = {"status": "error", "detail": detail, "traceback": traceback.format_exc()[-3000:]}
        return {**row, "outcome": "error", "reason": detail, "stats": stats}
    out: dict[str, Any] = {
        "status": result.status.value,
        "time_s": wall,
        "planner_time_s": result.time_s,
        "expanded": result.expanded,
        "detail": result.detail,
        "length": len(result.plan),
        "valid": None,
        "failure": "",
        "plan": "",
    }
    if result.status is PlanStatus.SOLVED:
        prediction = predict(task, result.plan, task.init)
        out["valid"] = prediction.status is Status.VALID
        out["prediction"] = prediction.status.value
        if prediction.failure is not None:
            out["failure"] = prediction.failure.describe()
        out["plan"] = plan_text(result.plan)
    outcome = _outcome(out, float(p["budget"]))
    return {**row, "outcome": outcome, "cpu_s": wall, "final_length": len(result.plan), "stats": out}


def _outcome(raw: dict[str, Any], budget: float) -> str:
    status = str(raw["status"])
    if status == "solved":
        if not raw["valid"]:
            return "invalid"
        return "solved" if raw["time_s"] <= budget else "over-budget"
    return status  # unsolvable | timeout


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
            size=c.meta.get("size"),
            seed=c.meta.get("seed"),
            params={
                "problem": c.problem,
                "budget": c.budget,
                "domain_text": c.domain_text,
                "problem_text": c.problem_text,
            },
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
    raw: dict[str, Any] = field(default_factory=dict)

    @property
    def solved(self) -> bool:
        return self.outcome == "solved"


def run_from_row(case: Case, row: dict[str, Any]) -> Run:
    """The :class:`Run` of a stored row; a row without stats was killed at its hard limit or lost its worker."""
    raw: dict[str, Any] = dict(row.get("stats") or {})
    outcome = str(row["outcome"])
    if not raw:
        outcome = "killed" if outcome == "timeout" else outcome
        raw = {"status": outcome, "detail": row.get("reason") or ""}
    length = raw.get("length") if raw.get("status") == "solved" else None
    time_s = raw.get("time_s", row.get("wall_s"))
    return Run(case.domain, case.problem, str(row["config"]), outcome, time_s, length, case.budget, raw)


Progress = Callable[[dict[str, Any], int, int], None]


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
    rows = {(r["case_id"], r["config"]): r for r in store.runs(CAMPAIGN, smoke)}
    return [
        run_from_row(c, rows[(case_id(c), p)]) for c in cases for p in planners if (case_id(c), p) in rows
    ]


def progress_line(cases: Sequence[Case]) -> Progress:
    """A progress callback printing one line per finished run on stderr."""
    by_id = {case_id(c): c for c in cases}

    def show(row: dict[str, Any], done: int, total: int) -> None:
        run = run_from_row(by_id[row["case_id"]], row)
        shown = f"{run.time_s:7.2f}s" if run.time_s is not None else "      -"
        extra = f" len {run.length}" if run.length is not None else ""
        detail = run.raw.get("failure") or run.raw.get("detail")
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
        notes.append("enhsp = flexrr's adapter, UP's default ENHSP parameters '-h hadd -s gbfs'")
    notes += [
        f"{name} = ENHSP through UP with '{params}'" for name, params in ENHSP_PARAMS.items() if name in kept
    ]
    return kept, notes


def meta(
    planners: Sequence[str],
    cases: Sequence[Case],
    notes: Sequence[str],
    workers: int,
    budgets: tuple[float, float, float],
    wall: float,
) -> dict[str, Any]:
    """What a run was: planners, workers, ``budgets`` (IPC, generated, grace), machine, wall time, notes."""
    rewritten = sorted({c.domain for c in cases if c.meta.get("either_rewritten_to")})
    either = [f"(either ...) types rewritten to named supertypes in {', '.join(rewritten)} (both planners)"]
    return {
        "planners": list(planners),
        "workers": workers,
        "cpus": os.cpu_count(),
        "budget": budgets[0],
        "gen_budget": budgets[1],
        "grace": budgets[2],
        "wall_s": wall,
        "python": platform.python_version(),
        "machine": platform.platform(),
        "enhsp_params": {"enhsp": "-h hadd -s gbfs (UP default)", **ENHSP_PARAMS},
        "enhsp_presets": dict(ENHSP_PRESETS),
        "started": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(time.time() - wall)),
        "pythonhashseed": os.environ.get("FLEXRR_WORKER_HASHSEED", "0"),  # the workers'
        "notes": (either if rewritten else []) + list(notes),
    }


def result_doc(
    runs: Sequence[Run], cases: Sequence[Case], planners: Sequence[str], meta: dict[str, Any]
) -> dict[str, Any]:
    """The JSON document of a run: meta, summary, targets, cases and runs."""
    summary = summarise(runs, cases, planners)
    return {
        "meta": meta,
        "summary": summary,
        "targets": targets(summary, planners),
        "targets_missed": [t.text for t in missed(summary, planners)],
        "cases": [
            {"group": c.group, "domain": c.domain, "problem": c.problem, "budget": c.budget, **c.meta}
            for c in cases
        ],
        "runs": [
            {**{k: v for k, v in asdict(r).items() if k != "raw"}, **r.raw, "outcome": r.outcome}
            for r in runs
        ],
    }


# --------------------------------------------------------------------------- summary


def _geomean(values: Sequence[float]) -> float | None:
    return math.exp(sum(math.log(v) for v in values) / len(values)) if values else None


RunsBy = dict[tuple[str, str, str], Run]


def enhsp_configs(planners: Sequence[str]) -> list[str]:
    """The ENHSP configurations among ``planners``."""
    return [p for p in planners if p.startswith("enhsp") and p != PORTFOLIO]


def columns(planners: Sequence[str]) -> list[str]:
    """The summary's columns: ``planners``, and :data:`PORTFOLIO` when two or more ENHSP configurations ran."""
    return [*planners, PORTFOLIO] if len(enhsp_configs(planners)) >= 2 else list(planners)


def portfolio_run(tried: Sequence[Run]) -> Run:
    """The virtual portfolio's run of one problem over the ENHSP configurations' runs ``tried``.

    Solved when one of them solved it, with the time and plan of the fastest that did; otherwise
    ``unsolvable`` when one proved it (and none solved it), else the first's outcome.
    """
    solved = [r for r in tried if r.solved]
    base = tried[0]
    if solved:
        best = min(solved, key=lambda r: (r.time_s if r.time_s is not None else math.inf, r.length or 0))
        return Run(
            base.domain,
            base.problem,
            PORTFOLIO,
            "solved",
            best.time_s,
            best.length,
            base.budget,
            {"by": best.planner},
        )
    proved = [r for r in tried if r.outcome == "unsolvable"]
    outcome = proved[0].outcome if proved else base.outcome
    return Run(base.domain, base.problem, PORTFOLIO, outcome, base.time_s, None, base.budget, {})


def summarise(runs: Sequence[Run], cases: Sequence[Case], planners: Sequence[str]) -> dict[str, Any]:
    """Coverage, times and lengths per problem set and per suite (``totals``, the IPC-2023 dataset's, or the
    shipped IPC-2023 domains when the dataset was not run); disagreements, invalid plans, refuted 'unsolvable's.

    With two or more ENHSP configurations the per-problem best of them, :data:`PORTFOLIO`, is a column.
    """
    by: RunsBy = {(r.domain, r.problem, r.planner): r for r in runs}
    cols = columns(planners)
    if PORTFOLIO in cols:
        configs = enhsp_configs(planners)
        for c in cases:
            by[(c.domain, c.problem, PORTFOLIO)] = portfolio_run(
                [by[(c.domain, c.problem, p)] for p in configs]
            )
    domains = list(dict.fromkeys(c.domain for c in cases))
    per_domain = [
        _domain_row(domain, [c for c in cases if c.domain == domain], cols, by) for domain in domains
    ]
    suite = [c for c in cases if c.group == IPC2023_SUITE and not c.meta.get("same_as")]
    totals = [_domain_row(f"total {IPC2023_SUITE}", suite, cols, by)] if suite else []
    return {
        "columns": cols,
        "per_domain": per_domain,
        "totals": totals,
        **_exceptions(runs, cases, planners, by),
    }


def _domain_row(domain: str, problems: list[Case], planners: Sequence[str], by: RunsBy) -> dict[str, Any]:
    row: dict[str, Any] = {"domain": domain, "problems": len(problems), "coverage": {}, "versus": {}}
    group = {c.group for c in problems}
    row["group"] = group.pop() if len(group) == 1 else "mixed"
    row["errors"] = {
        p: sum(1 for c in problems if by[(c.domain, c.problem, p)].outcome == "error") for p in planners
    }
    if same := {str(c.meta["same_as"]).split("/")[0] for c in problems if c.meta.get("same_as")}:
        row["same_as"] = sorted(same)
    for p in planners:
        row["coverage"][p] = sum(1 for c in problems if by[(c.domain, c.problem, p)].solved)
    # decided: solved, or declared unsolvable with no other planner finding a valid plan
    refuted = {
        (c.domain, c.problem) for c in problems if any(by[(c.domain, c.problem, p)].solved for p in planners)
    }
    row["decided"] = {
        p: sum(
            1
            for c in problems
            if by[(c.domain, c.problem, p)].solved
            or (by[(c.domain, c.problem, p)].outcome == "unsolvable" and (c.domain, c.problem) not in refuted)
        )
        for p in planners
    }
    row["median_time"] = {}
    for p in planners:
        times = [
            t
            for c in problems
            if by[(c.domain, c.problem, p)].solved and (t := by[(c.domain, c.problem, p)].time_s) is not None
        ]
        row["median_time"][p] = statistics.median(times) if times else None
    known = [c for c in problems if c.meta.get("reference") in ("plan-valid", "witness-valid", "recon-valid")]
    if known:
        row["known_solvable"] = len(known)
        row["coverage_known_solvable"] = {
            p: sum(1 for c in known if by[(c.domain, c.problem, p)].solved) for p in planners
        }
    if "builtin" in planners:
        for other in planners:
            if other == "builtin":
                continue
            both = [
                (by[(c.domain, c.problem, "builtin")], by[(c.domain, c.problem, other)])
                for c in problems
                if by[(c.domain, c.problem, "builtin")].solved and by[(c.domain, c.problem, other)].solved
            ]
            tb = [max(b.time_s or 0.0, TIME_FLOOR_S) for b, _ in both]
            to = [max(o.time_s or 0.0, TIME_FLOOR_S) for _, o in both]
            lengths = [(b.length, o.length) for b, o in both if b.length and o.length]
            row["versus"][other] = {
                "both_solved": len(both),
                "median_time_builtin": statistics.median(tb) if tb else None,
                f"median_time_{other}": statistics.median(to) if to else None,
                "time_ratio_geomean": _geomean([o / b for b, o in zip(tb, to, strict=True)]),
                "length_ratio_geomean": _geomean([o / b for b, o in lengths]),
                "total_length_builtin": sum(b for b, _ in lengths),
                f"total_length_{other}": sum(o for _, o in lengths),
            }
    return row


def _exceptions(
    runs: Sequence[Run], cases: Sequence[Case], planners: Sequence[str], by: RunsBy
) -> dict[str, Any]:
    # problems where exactly one planner of a pair succeeded, invalid plans, unsolvable claims refuted
    differences: list[dict[str, Any]] = []
    for c in cases:
        outcomes = {p: by[(c.domain, c.problem, p)] for p in planners}
        if len({r.solved for r in outcomes.values()}) > 1:
            differences.append(
                {
                    "domain": c.domain,
                    "problem": c.problem,
                    **{p: _brief(r) for p, r in outcomes.items()},
                }
            )
    invalid = [
        {
            "domain": r.domain,
            "problem": r.problem,
            "planner": r.planner,
            "failure": r.raw.get("failure"),
            "prediction": r.raw.get("prediction"),
            "length": r.length,
            "plan": r.raw.get("plan"),
        }
        for r in runs
        if r.outcome == "invalid"
    ]
    refuted: list[dict[str, Any]] = []
    for c in cases:
        tried = [by[(c.domain, c.problem, p)] for p in planners]
        if any(r.solved for r in tried):
            refuted += [
                {
                    "domain": c.domain,
                    "problem": c.problem,
                    "planner": r.planner,
                    "detail": r.raw.get("detail"),
                }
                for r in tried
                if r.outcome == "unsolvable"
            ]
    return {
        "differences": differences,
        "invalid_plans": invalid,
        "refuted_unsolvable": refuted,
    }


def _brief(run: Run) -> str:
    if run.solved:
        return f"solved {run.time_s:.2f}s len {run.length}"
    t = f" {run.time_s:.1f}s" if run.time_s is not None else ""
    detail = run.raw.get("failure") or run.raw.get("detail") or ""
    return f"{run.outcome}{t}" + (f" ({detail})" if detail else "")


class Verdict(Enum):
    MET = "met"
    MISSED = "NOT met"
    INFO = "info"  # a figure, not a target


@dataclass(frozen=True)
class Target:
    """One of the issue's targets checked against a run (or a figure stated next to them)."""

    text: str
    verdict: Verdict

    @property
    def line(self) -> str:
        return self.text if self.verdict is Verdict.INFO else f"{self.text} -> {self.verdict.value}"


def _met(ok: bool) -> Verdict:
    return Verdict.MET if ok else Verdict.MISSED


def targets(summary: dict[str, Any], planners: Sequence[str]) -> list[str]:
    """The issue's targets, checked against this run, as lines."""
    return [t.line for t in checks(summary, planners)]


def missed(summary: dict[str, Any], planners: Sequence[str]) -> list[Target]:
    """The targets this run misses (``bench/planner.py`` exits 1 when there is one)."""
    return [t for t in checks(summary, planners) if t.verdict is Verdict.MISSED]


def checks(summary: dict[str, Any], planners: Sequence[str]) -> list[Target]:
    """The issue's targets: IPC-2002, the generated problems, the IPC-2023 suite (:func:`ipc2023_checks`)."""
    if "builtin" not in planners:
        return []
    out: list[Target] = []
    rows = {r["domain"]: r for r in summary["per_domain"]}
    for other in (p for p in planners if p != "builtin"):
        for domain in TARGET_IPC:
            if domain in rows:
                cov, n = rows[domain]["coverage"], rows[domain]["problems"]
                out.append(
                    Target(
                        f"IPC {domain}: builtin {cov['builtin']}/{n} vs {other} {cov[other]}/{n}: "
                        f"target (builtin >= {other})",
                        _met(cov["builtin"] >= cov[other]),
                    )
                )
    return out + _generated_checks(summary["per_domain"]) + ipc2023_checks(summary, planners)


def _generated_checks(per_domain: Sequence[dict[str, Any]]) -> list[Target]:
    gen = [r for r in per_domain if r["domain"].startswith("gen-")]
    if not gen:
        return []
    solved = sum(r["coverage"]["builtin"] for r in gen)
    total = sum(r["problems"] for r in gen)
    decided = sum(r["decided"]["builtin"] for r in gen)
    out = [
        Target(f"generated: builtin {solved}/{total}: target (100 %)", _met(solved == total)),
        Target(
            f"generated, solved or declared unsolvable (not refuted): builtin {decided}/{total}", Verdict.INFO
        ),
    ]
    known = sum(r.get("known_solvable", 0) for r in gen)
    if known:
        ksolved = sum(r.get("coverage_known_solvable", {}).get("builtin", 0) for r in gen)
        out.append(
            Target(
                "generated, known solvable (generator plan or witness valid, or ReCon reconfigures the plan): "
                f"builtin {ksolved}/{known}",
                Verdict.INFO,
            )
        )
    return out


def ipc2023_checks(summary: dict[str, Any], planners: Sequence[str]) -> list[Target]:
    """Issue 18's IPC-2023 targets: per domain, builtin >= the best ENHSP configuration; in total,
    builtin >= the per-problem best of ENHSP's configurations; every plan valid.

    A domain where every built-in run is an error (flexrr cannot parse or ground it) misses its target.
    """
    configs = enhsp_configs(planners)
    rows = [r for r in summary["per_domain"] if r["group"] == IPC2023_SUITE]
    if "builtin" not in planners or not configs or not rows:
        return []
    out: list[Target] = []
    for r in rows:
        cov, n = r["coverage"], r["problems"]
        best = max(configs, key=lambda p: cov[p])
        broken = r["errors"]["builtin"] == n
        note = " (flexrr cannot load it: every run an error)" if broken else ""
        out.append(
            Target(
                f"IPC-2023 {r['domain']}: builtin {cov['builtin']}/{n} vs best ENHSP configuration "
                f"{best} {cov[best]}/{n}{note}: target (builtin >= it)",
                _met(cov["builtin"] >= cov[best] and not broken),
            )
        )
    for t in summary["totals"]:
        cov, n = t["coverage"], t["problems"]
        bar = cov[PORTFOLIO] if PORTFOLIO in cov else max(cov[p] for p in configs)
        out.append(
            Target(
                f"IPC-2023 total: builtin {cov['builtin']}/{n} vs per-problem best of "
                f"{', '.join(configs)} {bar}/{n}: target (builtin >= it)",
                _met(cov["builtin"] >= bar),
            )
        )
        versus = t["versus"].get(PORTFOLIO) or t["versus"].get(configs[0], {})
        if versus:
            out.append(
                Target(
                    _ratios_text(versus, PORTFOLIO if PORTFOLIO in t["versus"] else configs[0]), Verdict.INFO
                )
            )
    names = {r["domain"] for r in rows}
    invalid = [d for d in summary["invalid_plans"] if d["domain"] in names]
    own = [d for d in invalid if d["planner"] == "builtin"]
    out.append(
        Target(f"IPC-2023: {len(own)} invalid built-in plan(s): target (every plan valid)", _met(not own))
    )
    if others := len(invalid) - len(own):
        out.append(
            Target(f"IPC-2023: {others} ENHSP plan(s) flexrr's predictor rejects (not solved)", Verdict.INFO)
        )
    return out


def _ratios_text(versus: dict[str, Any], other: str) -> str:
    def fmt(v: float | None) -> str:
        return "-" if v is None else f"{v:.2f}"

    return (
        f"IPC-2023 total, on the {versus['both_solved']} problems both solved: geometric-mean time ratio "
        f"({other} / builtin) {fmt(versus['time_ratio_geomean'])}, plan-length ratio "
        f"{fmt(versus['length_ratio_geomean'])}"
    )


# --------------------------------------------------------------------------- printing


def _fmt_time(t: float | None) -> str:
    return "-" if t is None else (f"{t:.3f}" if t < 10 else f"{t:.1f}")


def print_report(
    runs: Sequence[Run],
    cases: Sequence[Case],
    planners: Sequence[str],
    summary: dict[str, Any],
    meta: dict[str, Any],
) -> None:
    by = {(r.domain, r.problem, r.planner): r for r in runs}
    head = f"{'domain':24s} {'problem':24s}" + "".join(
        f" | {p + ' status':>16s} {'time s':>7s} {'len':>4s}" for p in planners
    )
    print(head)
    print("-" * len(head))
    for c in cases:
        line = f"{c.domain:24s} {c.problem:24s}"
        for p in planners:
            r = by[(c.domain, c.problem, p)]
            length = "" if r.length is None else str(r.length)
            line += f" | {r.outcome:>16s} {_fmt_time(r.time_s):>7s} {length:>4s}"
        print(line)
    print()
    print(
        "Per domain (times: wall seconds around solve(); 'median s': over the problems that planner solved;"
    )
    print("in the second table, medians and ratios over problems both solved;")
    print(
        "ratio = other / builtin, geometric mean; > 1 means the built-in planner is faster / its plans shorter)"
    )
    _print_coverage(summary, planners)
    rows = [*summary["per_domain"], *summary.get("totals", [])]
    vs_head = f"{'domain':24s} {'other':15s} {'both':>4s} {'med builtin':>11s} {'med other':>10s} {'time ratio':>10s} {'len ratio':>9s}"
    print(vs_head)
    for row in rows:
        for other, v in row["versus"].items():
            ratio = "-" if v["time_ratio_geomean"] is None else f"{v['time_ratio_geomean']:.2f}"
            lratio = "-" if v["length_ratio_geomean"] is None else f"{v['length_ratio_geomean']:.2f}"
            print(
                f"{row['domain']:24s} {other:15s} {v['both_solved']:4d} {_fmt_time(v['median_time_builtin']):>11s} "
                f"{_fmt_time(v[f'median_time_{other}']):>10s} {ratio:>10s} {lratio:>9s}"
            )
    print()
    _print_exceptions(summary, planners)
    lines = targets(summary, planners)
    if lines:
        print("Targets:")
        for line in lines:
            print("  " + line)
        print()
    print(
        f"workers {meta['workers']} on {meta['cpus']} CPU(s) (parallel runs share the cores), "
        f"budget {meta['budget']} s (generated {meta['gen_budget']} s), grace {meta['grace']} s, "
        f"wall time {meta['wall_s']:.0f} s"
    )
    for note in meta["notes"]:
        print("note: " + note)


def _print_coverage(summary: dict[str, Any], planners: Sequence[str]) -> None:
    cols = summary.get("columns", list(planners))
    rows = [*summary["per_domain"], *summary.get("totals", [])]
    cov_head = f"{'domain':24s} {'n':>3s}" + "".join(f" {p + ' cov':>13s} {'median s':>8s}" for p in cols)
    print(cov_head)
    for row in rows:
        line = f"{row['domain']:24s} {row['problems']:3d}"
        line += "".join(f" {row['coverage'][p]:>13d} {_fmt_time(row['median_time'][p]):>8s}" for p in cols)
        dec = row["decided"]
        if any(dec[p] != row["coverage"][p] for p in cols):
            line += "   (solved or unsolvable: " + ", ".join(f"{p} {dec[p]}" for p in cols) + ")"
        if "known_solvable" in row:
            ks = row["coverage_known_solvable"]
            line += (
                f"   (known solvable {row['known_solvable']}: "
                + ", ".join(f"{p} {ks[p]}" for p in cols)
                + ")"
            )
        if row.get("errors", {}).get("builtin") == row["problems"]:
            line += "   (every run an error: flexrr cannot load the domain)"
        if row.get("same_as"):
            line += f"   (same files as {', '.join(row['same_as'])}: its runs)"
        print(line)
    print()


def markdown_table(summary: dict[str, Any], planners: Sequence[str]) -> str:
    """The per-domain coverage table as markdown (for the README): one column per planner, the virtual
    portfolio's, and the time and plan-length ratios (geometric means, other / builtin, over the problems
    both solved) against the portfolio (or the only ENHSP configuration)."""
    cols = summary.get("columns", list(planners))
    configs = enhsp_configs(planners)
    against = PORTFOLIO if PORTFOLIO in cols else (configs[0] if configs else None)
    head = ["domain", "n", *(f"`{c}`" for c in cols)]
    if against and "builtin" in planners:
        head += [f"time ratio vs `{against}`", f"length ratio vs `{against}`"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] + ["---:"] * (len(head) - 1)) + "|"]
    for row in [*summary["per_domain"], *summary.get("totals", [])]:
        cells = [row["domain"], str(row["problems"]), *(str(row["coverage"][c]) for c in cols)]
        if row.get("errors", {}).get("builtin") == row["problems"]:
            cells[0] += " (not loaded)"
        if row.get("same_as"):
            cells[0] += f" (= {', '.join(row['same_as'])})"
        if against and "builtin" in planners:
            v = row["versus"].get(against, {})
            cells += [_ratio_cell(v, "time_ratio_geomean"), _ratio_cell(v, "length_ratio_geomean")]
        if row["domain"].startswith("total"):
            cells = [f"**{c}**" for c in cells]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _ratio_cell(versus: dict[str, Any], key: str) -> str:
    value = versus.get(key)
    return "-" if value is None else f"{value:.2f} ({versus['both_solved']})"


def _print_exceptions(summary: dict[str, Any], planners: Sequence[str]) -> None:
    def where(d: dict[str, Any]) -> str:
        return f"  {d['domain']}/{d['problem']}"

    listings: tuple[tuple[str, str, Callable[[dict[str, Any]], str]], ...] = (
        (
            "differences",
            "Problems where the planners disagree on success:",
            lambda d: "; ".join(f"{p}: {d[p]}" for p in planners),
        ),
        (
            "invalid_plans",
            "INVALID plans (counted as failures):",
            lambda d: f"{d['planner']}: {d['prediction']}, {d['failure']}",
        ),
        (
            "refuted_unsolvable",
            "'Unsolvable' answers refuted by another planner's valid plan:",
            lambda d: f"{d['planner']}: {d['detail']}",
        ),
    )
    for key, title, line in listings:
        if summary[key]:
            print(title)
            for d in summary[key]:
                print(where(d) + (": " if key == "differences" else " ") + line(d))
            print()
        elif key == "invalid_plans":
            print("Every plan found was replayed with flexrr's predictor from the initial state: all valid.")
            print()


# --------------------------------------------------------------------------- main
