"""Benchmark: flexrr's built-in numeric planner vs ENHSP, side by side, same problems, same budget.

Problems:

* IPC-2002 numeric zenotravel, driverlog, driverlog-hard and rovers p01–p20
  (``/work/shared/benchmarks/<domain>-numeric/``), default budget 60 s;
* when :mod:`flexrr.generate` imports, generated problems of the §7.2 sizes
  (ZenoTravel 4–13 passengers — the generator draws 4–10 cities —, DriverLog
  5–30 locations, Rover 5–50 sites medium and with the hard-case
  constraints), on the shipped MMA domains, default budget 10 s.

Planners (``--planners``):

* ``builtin`` — ``make_planner("builtin")`` (lazy GBFS, h_FF, helpful actions);
* ``enhsp`` — ``make_planner("enhsp")``: flexrr's adapter, ENHSP through
  Unified Planning with UP's default ENHSP parameters ``-h hadd -s gbfs``;
* ``enhsp-dap`` — the same path (flexrr's flattened PDDL, UP's reader, UP's
  ENHSP engine) with ``-h hadd -s gbfs -dap``: ENHSP's AIBR preprocessing
  off. With it on (the default), this ENHSP build declares every IPC-2002
  driverlog-hard problem unsolvable although valid plans exist;
* ``enhsp-ha`` — the same with ``-h hadd -s gbfs -ha true -dap``: helpful
  actions on. ENHSP *prunes* to helpful actions, so this search is
  incomplete and answers "unsolvable" on some solvable problems.

Every (problem, planner) run is its own process, in its own session, killed
with its whole process tree (ENHSP's JVM included, which UP starts in a
session of its own) ``--grace`` seconds after the budget. A run counts as solved when the planner says so within the
budget *and* the plan, replayed with flexrr's predictor from the initial
state, is valid; an invalid plan is a failure and is listed. Times are wall
time around ``planner.solve()`` in the child process, after parsing and
grounding: for the built-in planner they include compiling the relaxed
task, for ENHSP writing the flattened PDDL, UP's parsing and the JVM start.
With ``--workers 2`` two runs share the machine's cores; times are recorded
with the number of workers.

IPC-2002 zenotravel declares ``(at ?x - (either person aircraft) ...)``,
which neither UP's PDDL reader nor ENHSP's parser accepts; unless
``--keep-either``, every ``(either A B)`` becomes a new type ``A-or-B``
(``A B - A-or-B``, ``A-or-B`` under A's and B's common parent) in the domain
text, for both planners — the same task, grounded the same way.

Usage::

    .venv/bin/python bench/planner.py --smoke                       # a few small problems, < 2 min
    .venv/bin/python bench/planner.py --domains ipc --out /tmp/ipc.json
    .venv/bin/python bench/planner.py --domains generated --out /tmp/gen.json
    .venv/bin/python bench/planner.py --domains rovers-numeric --problems p01-p10 --budget 30
    .venv/bin/python bench/planner.py --planners builtin,enhsp,enhsp-ha --json
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import multiprocessing as mp
import os
import platform
import re
import signal
import statistics
import sys
import time
import traceback
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.lang.planfile import parse_plan_text
from flexrr.plan.external import EnhspPlanner, enhsp_available
from flexrr.plan.planner import PlanStatus
from flexrr.plan.registry import make_planner
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import bind_plan, plan_text

DEFAULT_BENCHMARKS = Path(__file__).resolve().parents[2] / "shared" / "benchmarks"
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
LOAD_LIMIT_S = 180.0  # parsing + grounding in the child, before the budget starts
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
    frontier = ["object"]
    while frontier:
        nxt = [t for t in parent if parent[t] in frontier and t not in ordered]
        ordered.extend(nxt)
        frontier = nxt
    decl = " ".join(f"{t} - {parent[t]}" for t in ordered)
    body = text[: start.end()] + " " + decl + text[end:]
    return _EITHER.sub(lambda m: "-or-".join(m.group(1).lower().split()), body), names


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


# --------------------------------------------------------------------------- planners


def EnhspWithParams(name: str, params: str) -> EnhspPlanner:
    """ENHSP through flexrr's own adapter, with ENHSP options of its own."""
    return EnhspPlanner(params=params, name=name)


def build_planner(name: str) -> Any:
    if name in ENHSP_PARAMS:
        return EnhspWithParams(name, ENHSP_PARAMS[name])
    return make_planner(name)


# --------------------------------------------------------------------------- one run (child process)


def _child(conn: Connection, case: Case, planner_name: str) -> None:
    os.setsid()  # own process group: the parent kills it and every process it started
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # planner chatter must not mix with the bench's stdout (--json)
    try:
        domain = domain_from_text(case.domain_text, f"{case.domain}/domain.pddl")
        task = ground(domain, problem_from_text(case.problem_text, domain, f"{case.domain}/{case.problem}"))
        conn.send(("ready", None))
        planner = build_planner(planner_name)
        t0 = time.perf_counter()
        result = planner.solve(task, task.init, task.goal, case.budget)
        wall = time.perf_counter() - t0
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
        conn.send(("done", out))
    except BaseException as exc:
        lines = traceback.format_exception_only(type(exc), exc)
        conn.send(("error", {"detail": lines[-1].strip()[:500], "traceback": traceback.format_exc()[-3000:]}))
    finally:
        conn.close()


# --------------------------------------------------------------------------- scheduler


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


def _outcome(raw: dict[str, Any], budget: float) -> str:
    status = raw["status"]
    if status == "solved":
        if not raw["valid"]:
            return "invalid"
        return "solved" if raw["time_s"] <= budget else "over-budget"
    return status  # unsolvable | timeout


def _descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (from /proc; empty where there is no /proc)."""
    children: dict[int, list[int]] = {}
    try:
        entries = os.listdir("/proc")
    except OSError:
        return []
    for entry in entries:
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    out: list[int] = []
    stack = [pid]
    while stack:
        for child in children.get(stack.pop(), ()):
            out.append(child)
            stack.append(child)
    return out


def _kill_tree(pid: int) -> None:
    """Kill the run's process group and every process below it.

    Unified Planning starts ENHSP's JVM in a session of its own
    (``start_new_session=True``), out of reach of the group kill, so the
    child's group is stopped first (it can start nothing new), then each
    descendant is killed by pid, then the group.
    """
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGSTOP)
    for p in _descendants(pid):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(p, signal.SIGKILL)
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)


def run_all(
    cases: Sequence[Case], planners: Sequence[str], workers: int, grace: float, quiet: bool
) -> list[Run]:
    ctx = mp.get_context("fork")
    jobs = [(i, p) for i in range(len(cases)) for p in planners]
    jobs.reverse()  # pop() from the end: problem order
    running: dict[Connection, dict[str, Any]] = {}
    done: list[Run] = []
    total = len(jobs)

    def finish(entry: dict[str, Any], outcome: str, raw: dict[str, Any]) -> None:
        case = cases[entry["case"]]
        proc = entry["proc"]
        _kill_tree(proc.pid)
        proc.join(timeout=5)
        entry["conn"].close()
        t = raw.get("time_s")
        if outcome == "killed":
            t = time.perf_counter() - entry["ready_at"] if entry["ready_at"] else None
        length = raw.get("length") if raw.get("status") == "solved" else None
        run = Run(case.domain, case.problem, entry["planner"], outcome, t, length, case.budget, raw)
        done.append(run)
        if not quiet:
            shown = f"{t:7.2f}s" if t is not None else "      -"
            extra = f" len {length}" if length is not None else ""
            note = (
                f"  [{raw.get('failure') or raw.get('detail')}]"
                if outcome not in ("solved", "timeout")
                else ""
            )
            print(
                f"[{len(done):4d}/{total}] {case.domain:24s} {case.problem:24s} {entry['planner']:9s} "
                f"{outcome:11s} {shown}{extra}{note}",
                file=sys.stderr,
                flush=True,
            )

    try:
        while jobs or running:
            while jobs and len(running) < workers:
                index, planner = jobs.pop()
                parent_conn, child_conn = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(child_conn, cases[index], planner), daemon=True)
                proc.start()
                child_conn.close()
                now = time.perf_counter()
                running[parent_conn] = {
                    "case": index,
                    "planner": planner,
                    "proc": proc,
                    "conn": parent_conn,
                    "started": now,
                    "ready_at": None,
                    "deadline": now + LOAD_LIMIT_S,
                }
            ready = wait(list(running), timeout=0.25)
            for conn in ready:
                entry = running[conn]  # type: ignore[index]
                try:
                    kind, payload = conn.recv()  # type: ignore[union-attr]
                except (EOFError, OSError):
                    del running[conn]  # type: ignore[arg-type]
                    code = entry["proc"].exitcode
                    finish(entry, "error", {"status": "error", "detail": f"child died (exit code {code})"})
                    continue
                if kind == "ready":
                    entry["ready_at"] = time.perf_counter()
                    entry["deadline"] = entry["ready_at"] + cases[entry["case"]].budget + grace
                    continue
                del running[conn]  # type: ignore[arg-type]
                if kind == "done":
                    finish(entry, _outcome(payload, cases[entry["case"]].budget), payload)
                else:
                    finish(entry, "error", {"status": "error", **payload})
            now = time.perf_counter()
            for conn, entry in list(running.items()):
                if now > entry["deadline"]:
                    del running[conn]
                    what = "load/ground" if entry["ready_at"] is None else "budget"
                    finish(entry, "killed", {"status": "killed", "detail": f"hard kill after {what} + grace"})
    except KeyboardInterrupt:
        for entry in running.values():
            _kill_tree(entry["proc"].pid)
        raise
    order = {(c.domain, c.problem): k for k, c in enumerate(cases)}
    done.sort(key=lambda r: (order[(r.domain, r.problem)], planners.index(r.planner)))
    return done


# --------------------------------------------------------------------------- summary


def _geomean(values: Sequence[float]) -> float | None:
    return math.exp(sum(math.log(v) for v in values) / len(values)) if values else None


def summarise(runs: Sequence[Run], cases: Sequence[Case], planners: Sequence[str]) -> dict[str, Any]:
    by: dict[tuple[str, str, str], Run] = {(r.domain, r.problem, r.planner): r for r in runs}
    domains = list(dict.fromkeys(c.domain for c in cases))
    per_domain: list[dict[str, Any]] = []
    for domain in domains:
        problems = [c for c in cases if c.domain == domain]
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
        known = [
            c for c in problems if c.meta.get("reference") in ("plan-valid", "witness-valid", "recon-valid")
        ]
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
        per_domain.append(row)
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
    refuted = []
    for c in cases:
        outcomes = [by[(c.domain, c.problem, p)] for p in planners]
        if any(r.solved for r in outcomes):
            refuted += [
                {
                    "domain": c.domain,
                    "problem": c.problem,
                    "planner": r.planner,
                    "detail": r.raw.get("detail"),
                }
                for r in outcomes
                if r.outcome == "unsolvable"
            ]
    return {
        "per_domain": per_domain,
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
    if summary["differences"]:
        print("Problems where the planners disagree on success:")
        for d in summary["differences"]:
            print(f"  {d['domain']}/{d['problem']}: " + "; ".join(f"{p}: {d[p]}" for p in planners))
        print()
    if summary["invalid_plans"]:
        print("INVALID plans (counted as failures):")
        for d in summary["invalid_plans"]:
            print(f"  {d['domain']}/{d['problem']} {d['planner']}: {d['prediction']}, {d['failure']}")
        print()
    else:
        print("Every plan found was replayed with flexrr's predictor from the initial state: all valid.")
        print()
    if summary["refuted_unsolvable"]:
        print("'Unsolvable' answers refuted by another planner's valid plan:")
        for d in summary["refuted_unsolvable"]:
            print(f"  {d['domain']}/{d['problem']} {d['planner']}: {d['detail']}")
        print()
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


# --------------------------------------------------------------------------- main


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="bench/planner.py",
        description="flexrr's built-in numeric planner vs ENHSP on the same problems with the same budget.",
    )
    sets = ", ".join([*IPC_DOMAINS, *GEN_SETS])
    parser.add_argument(
        "--domains",
        nargs="+",
        metavar="NAME",
        help=f"problem sets: {sets}, or 'ipc' / 'generated' for a group (default: all)",
    )
    parser.add_argument(
        "--problems", default="p01-p20", help="IPC problem numbers, e.g. p01-p10 or 1,5,20 (default p01-p20)"
    )
    parser.add_argument(
        "--budget", type=float, default=None, help="seconds per IPC problem and planner (default 60; smoke 5)"
    )
    parser.add_argument(
        "--gen-budget", type=float, default=None, help="seconds per generated problem (default 10; smoke 5)"
    )
    parser.add_argument(
        "--gen-seeds", type=int, default=3, help="generated problems per size (seeds 0..N-1, default 3)"
    )
    parser.add_argument(
        "--workers", type=int, default=2, help="runs in parallel (default 2; parallel runs affect times)"
    )
    parser.add_argument(
        "--grace", type=float, default=5.0, help="seconds after the budget before a hard kill (default 5)"
    )
    parser.add_argument(
        "--planners",
        default="builtin,enhsp",
        help=f"comma-separated, from {', '.join(PLANNERS)} (default builtin,enhsp); "
        + "; ".join(f"{k} = ENHSP '{v}'" for k, v in ENHSP_PARAMS.items()),
    )
    parser.add_argument(
        "--smoke",
        action="store_true",
        help="a handful of small problems (IPC p01-p02, smallest generated), < 2 min",
    )
    parser.add_argument(
        "--keep-either",
        action="store_true",
        help="do not rewrite (either ...) types (ENHSP then fails on zenotravel)",
    )
    parser.add_argument(
        "--benchmarks",
        type=Path,
        default=DEFAULT_BENCHMARKS,
        help=f"benchmark root (default {DEFAULT_BENCHMARKS})",
    )
    parser.add_argument(
        "--json", action="store_true", help="print the results as JSON on stdout instead of tables"
    )
    parser.add_argument("--out", type=Path, help="also write the results as JSON to this file")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    args = parser.parse_args(argv)

    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    for p in planners:
        if p not in PLANNERS:
            parser.error(f"unknown planner '{p}' (known: {', '.join(PLANNERS)})")
    notes: list[str] = []
    missing = enhsp_available()
    if missing is not None and any(p.startswith("enhsp") for p in planners):
        notes.append(f"ENHSP skipped: {missing}")
        planners = [p for p in planners if not p.startswith("enhsp")]
    if not planners:
        parser.error("no planner left to run")

    wanted = args.domains or ["ipc", "generated"]
    ipc_sel: list[str] = []
    gen_sel: list[str] = []
    for name in wanted:
        if name == "ipc":
            ipc_sel += list(IPC_DOMAINS)
        elif name == "generated":
            gen_sel += list(GEN_SETS)
        elif name in IPC_DOMAINS:
            ipc_sel.append(name)
        elif name in GEN_SETS:
            gen_sel.append(name)
        else:
            parser.error(f"unknown problem set '{name}' (known: {sets}, ipc, generated)")
    ipc_sel = list(dict.fromkeys(ipc_sel))
    gen_sel = list(dict.fromkeys(gen_sel))
    budget = args.budget if args.budget is not None else (5.0 if args.smoke else 60.0)
    gen_budget = args.gen_budget if args.gen_budget is not None else (5.0 if args.smoke else 10.0)
    numbers = [1, 2] if args.smoke else parse_problems(args.problems)

    try:
        cases = ipc_cases(args.benchmarks, ipc_sel, numbers, budget, args.keep_either)
    except ValueError as exc:
        parser.error(str(exc))
    if any(c.meta.get("either_rewritten_to") for c in cases):
        rewritten = sorted({c.domain for c in cases if c.meta.get("either_rewritten_to")})
        notes.append(
            f"(either ...) types rewritten to named supertypes in {', '.join(rewritten)} (both planners)"
        )
    gen, why = generated_cases(gen_sel, args.gen_seeds, gen_budget, args.smoke)
    if why:
        print(f"bench/planner.py: {why}", file=sys.stderr)
        notes.append(why)
    cases += gen
    if not cases:
        print("bench/planner.py: no problems selected", file=sys.stderr)
        return 2
    if "enhsp" in planners:
        notes.append("enhsp = flexrr's adapter, UP's default ENHSP parameters '-h hadd -s gbfs'")
    for name, params in ENHSP_PARAMS.items():
        if name in planners:
            notes.append(f"{name} = ENHSP through UP with '{params}'")

    if os.environ.get("PYTHONHASHSEED") is None:
        notes.append(
            "PYTHONHASHSEED not set: the built-in planner's tie-breaking follows string hashing, so its plans "
            "and times vary between runs (fixed within one run); set PYTHONHASHSEED=0 to repeat a run exactly"
        )
    if not args.quiet:
        print(
            f"bench/planner.py: {len(cases)} problems x {len(planners)} planners, {args.workers} worker(s)",
            file=sys.stderr,
        )
    t0 = time.perf_counter()
    runs = run_all(cases, planners, max(1, args.workers), args.grace, args.quiet)
    wall = time.perf_counter() - t0
    summary = summarise(runs, cases, planners)
    meta = {
        "planners": planners,
        "workers": args.workers,
        "cpus": os.cpu_count(),
        "budget": budget,
        "gen_budget": gen_budget,
        "grace": args.grace,
        "wall_s": wall,
        "python": platform.python_version(),
        "machine": platform.platform(),
        "enhsp_params": {"enhsp": "-h hadd -s gbfs (UP default)", **ENHSP_PARAMS},
        "started": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(time.time() - wall)),
        "pythonhashseed": os.environ.get("PYTHONHASHSEED"),
        "notes": notes,
    }
    result = {
        "meta": meta,
        "summary": summary,
        "targets": targets(summary, planners),
        "cases": [
            {"group": c.group, "domain": c.domain, "problem": c.problem, "budget": c.budget, **c.meta}
            for c in cases
        ],
        "runs": [
            {**{k: v for k, v in asdict(r).items() if k != "raw"}, **r.raw, "outcome": r.outcome}
            for r in runs
        ],
    }
    if args.out:
        args.out.write_text(json.dumps(result, indent=1))
    if args.json:
        json.dump(result, sys.stdout, indent=1)
        print()
    else:
        print_report(runs, cases, planners, summary, meta)
    return 0


if __name__ == "__main__":
    sys.exit(main())
