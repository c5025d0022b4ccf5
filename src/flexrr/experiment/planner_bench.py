"""The planner benchmark as a campaign: flexrr's built-in numeric planner vs ENHSP, same problems, same budget.

``bench/planner.py`` is the script over it. Problems: IPC-2002 numeric
zenotravel, driverlog, driverlog-hard and rovers p01-p20 (their texts read
by the script), default budget 60 s; generated problems of the §7.2 sizes
(ZenoTravel 4-13 passengers, DriverLog 5-30 locations, Rover 5-50 sites
medium and with the hard-case constraints) on the shipped MMA domains,
default budget 10 s.

Planners: ``builtin`` (lazy GBFS, h_FF, helpful actions); ``enhsp``
(flexrr's adapter, ENHSP through Unified Planning with UP's default
``-h hadd -s gbfs``); ``enhsp-dap`` (``-dap``: AIBR preprocessing off; with
it on, this ENHSP build declares every IPC-2002 driverlog-hard problem
unsolvable although valid plans exist); ``enhsp-ha`` (``-ha true -dap``:
ENHSP *prunes* to helpful actions, an incomplete search).

A job is one (problem, planner), run by :func:`planner_job` in a worker
process of :mod:`flexrr.experiment.runner`, killed with its whole process
tree (ENHSP's JVM included) at budget + grace + :data:`LOAD_MARGIN_S`; its
row is stored as it ends, so a run on the same ``--db`` resumes. A run is
solved when the planner says so within the budget *and* its plan, replayed
with flexrr's predictor from the initial state, is valid. Times are wall
time around ``planner.solve()`` after parsing and grounding.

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
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from flexrr.experiment.campaign import Runner, run_campaign
from flexrr.experiment.cases import Job, Selection
from flexrr.experiment.row import ErrorStats, PlannerStats, RowOutcome, RunRow
from flexrr.experiment.store import Store
from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.lang.planfile import parse_plan_text
from flexrr.plan.external import EnhspPlanner, enhsp_available
from flexrr.plan.planner import PlanStatus
from flexrr.plan.registry import make_planner
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import bind_plan, plan_text

CAMPAIGN = "planner"
IPC_DOMAINS = ("zenotravel-numeric", "driverlog-numeric", "driverlog-hard-numeric", "rovers-numeric")
#: The domains the issue's target names (built-in coverage at least ENHSP's within 60 s).
TARGET_IPC = ("zenotravel-numeric", "driverlog-numeric", "rovers-numeric")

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
ENHSP_PARAMS = {"enhsp-ha": ENHSP_HA_PARAMS, "enhsp-dap": ENHSP_DAP_PARAMS}
PLANNERS = ("builtin", "enhsp", "enhsp-ha", "enhsp-dap")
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
        if name == "ipc" or name in IPC_DOMAINS:
            ipc.extend(IPC_DOMAINS if name == "ipc" else (name,))
        elif name == "generated" or name in GEN_SETS:
            gen.extend(GEN_SETS if name == "generated" else (name,))
        else:
            known = ", ".join([*IPC_DOMAINS, *GEN_SETS])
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
    cases: list[Case] = []
    for name in domains:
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
                cases.append(Case("ipc2002", name, path.stem, domain_text, path.read_text(), budget, meta))
    return cases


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


def planner_job(job: Job) -> RunRow:
    """Parse, ground, solve with the job's planner, replay the plan: the job's row (times in ``stats``)."""
    p = job.params
    try:
        domain = domain_from_text(p["domain_text"], f"{job.domain}/domain.pddl")
        task = ground(domain, problem_from_text(p["problem_text"], domain, f"{job.domain}/{p['problem']}"))
        planner = build_planner(job.config)
        t0 = time.perf_counter()
        result = planner.solve(task, task.init, task.goal, float(p["budget"]))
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
    outcome = _outcome(out, float(p["budget"]))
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
        "cases": [
            {"group": c.group, "domain": c.domain, "problem": c.problem, "budget": c.budget, **c.meta}
            for c in cases
        ],
        "runs": [
            {
                **{k: v for k, v in asdict(r).items() if k not in ("stats", "reason")},
                **r.raw_json(),
                "outcome": r.outcome,
            }
            for r in runs
        ],
    }


# --------------------------------------------------------------------------- summary


def _geomean(values: Sequence[float]) -> float | None:
    return math.exp(sum(math.log(v) for v in values) / len(values)) if values else None


RunsBy = dict[tuple[str, str, str], Run]


def summarise(runs: Sequence[Run], cases: Sequence[Case], planners: Sequence[str]) -> dict[str, Any]:
    """Coverage, times and lengths per problem set; disagreements, invalid plans, refuted 'unsolvable's."""
    by: RunsBy = {(r.domain, r.problem, r.planner): r for r in runs}
    domains = list(dict.fromkeys(c.domain for c in cases))
    per_domain = [
        _domain_row(domain, [c for c in cases if c.domain == domain], planners, by) for domain in domains
    ]
    return {"per_domain": per_domain, **_exceptions(runs, cases, planners, by)}


def _domain_row(domain: str, problems: list[Case], planners: Sequence[str], by: RunsBy) -> dict[str, Any]:
    row: dict[str, Any] = {"domain": domain, "problems": len(problems), "coverage": {}, "versus": {}}
    for p in planners:
        row["coverage"][p] = sum(1 for c in problems if by[(domain, c.problem, p)].solved)
    # decided: solved, or declared unsolvable with no other planner finding a valid plan
    refuted = {c.problem for c in problems if any(by[(domain, c.problem, p)].solved for p in planners)}
    row["decided"] = {
        p: sum(
            1
            for c in problems
            if by[(domain, c.problem, p)].solved
            or (by[(domain, c.problem, p)].outcome == "unsolvable" and c.problem not in refuted)
        )
        for p in planners
    }
    row["median_time"] = {}
    for p in planners:
        times = [
            t
            for c in problems
            if by[(domain, c.problem, p)].solved and (t := by[(domain, c.problem, p)].time_s) is not None
        ]
        row["median_time"][p] = statistics.median(times) if times else None
    known = [c for c in problems if c.meta.get("reference") in ("plan-valid", "witness-valid", "recon-valid")]
    if known:
        row["known_solvable"] = len(known)
        row["coverage_known_solvable"] = {
            p: sum(1 for c in known if by[(domain, c.problem, p)].solved) for p in planners
        }
    if "builtin" in planners:
        for other in planners:
            if other == "builtin":
                continue
            both = [
                (by[(domain, c.problem, "builtin")], by[(domain, c.problem, other)])
                for c in problems
                if by[(domain, c.problem, "builtin")].solved and by[(domain, c.problem, other)].solved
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
            "failure": r.failure,
            "prediction": r.prediction,
            "length": r.length,
            "plan": r.plan,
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
                    "detail": r.detail,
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
    detail = run.failure or run.detail
    return f"{run.outcome}{t}" + (f" ({detail})" if detail else "")


def targets(summary: dict[str, Any], planners: Sequence[str]) -> list[str]:
    """The issue's targets, checked against this run."""
    lines: list[str] = []
    rows = {r["domain"]: r for r in summary["per_domain"]}
    if "builtin" not in planners:
        return lines
    for other in (p for p in planners if p != "builtin"):
        for domain in TARGET_IPC:
            if domain in rows:
                cov = rows[domain]["coverage"]
                verdict = "met" if cov["builtin"] >= cov[other] else "NOT met"
                lines.append(
                    f"IPC {domain}: builtin {cov['builtin']}/{rows[domain]['problems']} vs {other} "
                    f"{cov[other]}/{rows[domain]['problems']} -> target (builtin >= {other}) {verdict}"
                )
    gen = [r for r in summary["per_domain"] if r["domain"].startswith("gen-")]
    if gen:
        solved = sum(r["coverage"]["builtin"] for r in gen)
        total = sum(r["problems"] for r in gen)
        verdict = "met" if solved == total else "NOT met"
        lines.append(f"generated: builtin {solved}/{total} -> target (100 %) {verdict}")
        decided = sum(r["decided"]["builtin"] for r in gen)
        lines.append(f"generated, solved or declared unsolvable (not refuted): builtin {decided}/{total}")
        known = sum(r.get("known_solvable", 0) for r in gen)
        if known:
            ksolved = sum(r.get("coverage_known_solvable", {}).get("builtin", 0) for r in gen)
            lines.append(
                f"generated, known solvable (generator plan or witness valid, or ReCon reconfigures the plan): "
                f"builtin {ksolved}/{known}"
            )
    return lines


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
    cov_head = f"{'domain':24s} {'n':>3s}" + "".join(f" {p + ' cov':>13s} {'median s':>8s}" for p in planners)
    print(cov_head)
    for row in summary["per_domain"]:
        line = f"{row['domain']:24s} {row['problems']:3d}"
        line += "".join(
            f" {row['coverage'][p]:>13d} {_fmt_time(row['median_time'][p]):>8s}" for p in planners
        )
        dec = row["decided"]
        if any(dec[p] != row["coverage"][p] for p in planners):
            line += "   (solved or unsolvable: " + ", ".join(f"{p} {dec[p]}" for p in planners) + ")"
        if "known_solvable" in row:
            ks = row["coverage_known_solvable"]
            line += (
                f"   (known solvable {row['known_solvable']}: "
                + ", ".join(f"{p} {ks[p]}" for p in planners)
                + ")"
            )
        print(line)
    print()
    vs_head = f"{'domain':24s} {'other':9s} {'both':>4s} {'med builtin':>11s} {'med other':>10s} {'time ratio':>10s} {'len ratio':>9s}"
    print(vs_head)
    for row in summary["per_domain"]:
        for other, v in row["versus"].items():
            ratio = "-" if v["time_ratio_geomean"] is None else f"{v['time_ratio_geomean']:.2f}"
            lratio = "-" if v["length_ratio_geomean"] is None else f"{v['length_ratio_geomean']:.2f}"
            print(
                f"{row['domain']:24s} {other:9s} {v['both_solved']:4d} {_fmt_time(v['median_time_builtin']):>11s} "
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
