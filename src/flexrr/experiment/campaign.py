"""One campaign end to end — build its jobs, skip those done, run the rest, store rows — and its summary.

:func:`run_campaign` is what ``flexrr bench CAMPAIGN`` calls; it is
resumable by construction: the jobs whose (case, configuration) row exists
are not run again, every row is committed as its job ends, and the
campaign's ``finished_at`` is set only when no job is left. :func:`summarize`
turns a campaign's rows into the figures the thesis reports (competence,
median repair CPU, stability of Table 7.1; the six time buckets of §7.3;
§8.5's CPU time and plan length), with the thesis' values beside ours.
"""

from __future__ import annotations

import importlib.metadata
import json
import platform
import statistics
import subprocess
import time
import urllib.parse
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from flexrr.errors import UsageError
from flexrr.experiment.cases import CAMPAIGNS, Job, Selection, jobs_for
from flexrr.experiment.store import Store, owner_id


class Runner(Protocol):
    """Runs jobs somewhere and yields their rows as they end (local processes, a Dask cluster)."""

    def run(self, jobs: list[Job]) -> Iterable[dict[str, Any]]: ...

    def stop(self) -> None: ...


Progress = Callable[[dict[str, Any], int, int], None]  # (row, done so far, total)


@dataclass
class CampaignResult:
    """What a run did: how many jobs there were, were already done, ran now; whether it completed."""

    campaign: str
    smoke: bool
    total: int
    skipped: int
    ran: int
    errors: int
    complete: bool
    wall_s: float
    keys: list[tuple[str, str]] = field(default_factory=list)


def _editable_source() -> Path | None:
    """The source folder of an editable install of flexrr, as pip recorded it (PEP 610), else None."""
    try:
        text = importlib.metadata.distribution("flexrr").read_text("direct_url.json")
        doc = json.loads(text) if text else {}
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return None
    url = doc.get("url", "") if isinstance(doc, dict) else ""
    if not (isinstance(doc.get("dir_info"), dict) and doc["dir_info"].get("editable")) or not url.startswith(
        "file://"
    ):
        return None
    return Path(urllib.parse.unquote(urllib.parse.urlparse(url).path))


def versions() -> dict[str, str]:
    """The versions that produced a result: flexrr (and its git commit when run from a checkout), Python, solvers."""

    def dist(name: str) -> str:
        try:
            return importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            return "not installed"

    out = {
        "flexrr": dist("flexrr"),
        "python": platform.python_version(),
        "z3": dist("z3-solver"),
        "highspy": dist("highspy"),
        "platform": platform.platform(),
    }
    root = _editable_source()
    if root is not None and (root / ".git").exists():
        try:
            commit = subprocess.run(
                ["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                capture_output=True,
                text=True,
                timeout=5,
                check=False,
            ).stdout.strip()
            if commit:
                out["git"] = commit
        except (OSError, subprocess.SubprocessError):
            pass
    return out


#: Jobs claimed at a time, per worker: small enough that two processes on one database share a
#: campaign, large enough that the workers' start-up is paid rarely.
CLAIM_CHUNK = 4


def run_campaign(
    campaign: str,
    selection: Selection,
    store: Store,
    runner: Runner,
    command: str,
    progress: Progress | None = None,
    jobs: list[Job] | None = None,
) -> CampaignResult:
    """Run the jobs of ``campaign`` that have no row yet; every row is committed as its job ends.

    ``jobs`` replaces the campaign's own job list (tests). A
    KeyboardInterrupt stops the runner and propagates once what finished is
    stored.
    """
    if campaign not in CAMPAIGNS and jobs is None:
        raise ValueError(f"unknown campaign '{campaign}' (known: {', '.join(CAMPAIGNS)})")
    t0 = time.perf_counter()
    previous = store.campaign_row(campaign, selection.smoke)
    if (
        previous is not None
        and abs(float(previous["budget_scale"]) - selection.scale) > 1e-12
        and store.done(campaign, selection.smoke)
    ):
        raise UsageError(
            f"{store.path} holds {campaign} rows run with budgets × {previous['budget_scale']:g}, not "
            f"× {selection.scale:g}: use the same --budget-scale to resume, or another --db"
        )
    all_jobs = jobs if jobs is not None else jobs_for(campaign, selection)
    done = store.done(campaign, selection.smoke)
    todo = [j for j in all_jobs if j.key not in done]
    pending = bool(todo) or previous is None or previous["finished_at"] is None
    if pending:
        # a re-run with nothing left to do keeps the recorded command, start, end and wall time
        store.start_campaign(campaign, selection.smoke, command, selection.scale, versions())
    result = CampaignResult(
        campaign,
        selection.smoke,
        len(all_jobs),
        len(all_jobs) - len(todo),
        0,
        0,
        False,
        0.0,
        [j.key for j in all_jobs],
    )
    owner = owner_id()
    try:
        _run_claimed(store, runner, todo, result, progress)
    except KeyboardInterrupt:
        runner.stop()
        result.wall_s = time.perf_counter() - t0
        raise
    finally:
        store.release(owner)
    result.wall_s = time.perf_counter() - t0
    left = {j.key for j in all_jobs} - store.done(campaign, selection.smoke)
    result.complete = not left
    if result.complete and pending:
        store.finish_campaign(campaign, selection.smoke, result.wall_s, result.ran)
    return result


def _run_claimed(
    store: Store, runner: Runner, todo: list[Job], result: CampaignResult, progress: Progress | None
) -> None:
    """Run ``todo`` in chunks that this process claims first, so that another process on the same
    database runs the other jobs instead of the same ones."""
    owner = owner_id()
    by_key = {j.key: j for j in todo}
    chunk = CLAIM_CHUNK * max(1, int(getattr(runner, "workers", 1) or 1))
    finished = result.skipped
    while True:
        keys = store.claim(result.campaign, result.smoke, list(by_key), chunk, owner)
        if not keys:
            return
        batch = [by_key.pop(k) for k in keys]
        for row in runner.run(batch):
            store.write_run(row)
            result.ran += 1
            result.errors += row.get("outcome") == "error"
            finished += 1
            if progress is not None:
                progress(row, finished, result.total)


# ---------------------------------------------------------------------------------------- summaries

#: Table 7.1 (FLEX-RR, FLEX-REPLAN, FLEX-RR via REPLAN) by (domain, variant).
THESIS_STABILITY: dict[tuple[str, str], tuple[float, float, float | None]] = {
    ("rover", "medium"): (0.907, 0.709, None),
    ("rover", "hard"): (0.807, 0.646, 0.40),
    ("driverlog", ""): (0.971, 0.791, 0.85),
    ("zenotravel", ""): (0.97, 0.50, 0.62),
}
#: §7.2's competence figures where the text gives them (FLEX-RR, FLEX-R, FLEX-REPLAN).
THESIS_COMPETENCE: dict[tuple[str, str], str] = {
    ("zenotravel", ""): "FLEX-RR 100 %, FLEX-R 99 %, FLEX-REPLAN ~75 % (Fig. 7.2)",
    ("driverlog", ""): "FLEX-RR high, FLEX-R lower (DMAPs proven infeasible), FLEX-REPLAN low (Fig. 7.4)",
    ("rover", "medium"): "FLEX-RR high, FLEX-R 91.4 % (Fig. 7.6)",
    ("rover", "hard"): "FLEX-RR high, FLEX-R 80.6 % (Fig. 7.6)",
}
#: §7.3's six buckets (upper bounds in seconds; beyond the last, or unanswered: failure).
BUCKETS = (("very fast", 0.1), ("fast", 1.0), ("normal", 5.0), ("slow", 15.0), ("very slow", 60.0))
LENGTH_CLASSES = {
    "rover": ((1, 10), (11, 20), (21, 30), (31, 40), (41, 50)),
    "driverlog": ((1, 15), (16, 30), (31, 45), (46, 60), (61, 75)),
}
ANSWERED = ("reconfigured", "infeasible", "already-valid")


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _mean(values: list[float]) -> float | None:
    return statistics.fmean(values) if values else None


def bucket(row: dict[str, Any], optimise: bool) -> str:
    """The §7.3 bucket of a scaling row: by its solve CPU time, ``failure`` when not answered (optimum not proven)."""
    answered = row["outcome"] in ANSWERED
    if optimise and row["outcome"] == "reconfigured" and not row.get("optimal"):
        answered = False
    if not answered or row["cpu_s"] is None:
        return "failure"
    for name, limit in BUCKETS:
        if row["cpu_s"] <= limit:
            return name
    return "failure"


def summarize(campaign: str, rows: list[dict[str, Any]], budget_scale: float = 1.0) -> dict[str, Any]:
    """The campaign's figures as tables: ``{"campaign", "tables": [{"title", "columns", "rows"}], ...}``."""
    if campaign in ("competence", "competence-tight"):
        return _competence_summary(rows)
    if campaign in ("scaling", "optimise"):
        return _scaling_summary(campaign, rows, budget_scale)
    if campaign == "kernel-replanning":
        return _kernel_summary(rows)
    if campaign == "acts":
        from flexrr.experiment.acts import acts_summary

        return acts_summary(rows)
    return {"campaign": campaign, "tables": []}


def _group_label(domain: str, variant: str) -> str:
    return f"{domain} {variant}".strip()


def _competence_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    groups = sorted({(r["domain"], r["variant"]) for r in rows}, key=lambda g: (g[0] != "zenotravel", g))
    table = []
    checks = []
    for domain, variant in groups:
        mine = [r for r in rows if r["domain"] == domain and r["variant"] == variant]
        per_config: dict[str, dict[str, Any]] = {}
        for config in ("flex-rr", "flex-r", "flex-replan"):
            rs = [r for r in mine if r["config"] == config]
            if not rs:
                continue
            ok = [r for r in rs if r["outcome"] == "success"]
            repairs = [float(c) for r in rs for c in (r["repair_cpu"] or [])]
            outcomes = Counter(r["outcome"] for r in rs)
            entry = {
                "group": _group_label(domain, variant),
                "config": config,
                "cases": len(rs),
                "competence": len(ok) / len(rs),
                "outcomes": dict(outcomes),
                "repairs": len(repairs),
                "median_repair_cpu_s": _median(repairs),
                "median_case_cpu_s": _median([float(r["cpu_s"]) for r in ok if r["cpu_s"] is not None]),
                "mean_stability": _mean([float(r["stability"]) for r in ok if r["stability"] is not None]),
            }
            if config != "flex-r":
                # failures where the planner proved the goal unreachable from the observed state: no repair existed
                entry["unreachable_failures"] = sum(
                    1
                    for r in rs
                    if r["outcome"] == "failure"
                    and ((r["stats"] or {}).get("calls", {}).get("replan", {}).get("unsolvable", 0) > 0)
                )
            if config == "flex-rr":
                via = [
                    float(r["stability"])
                    for r in ok
                    if r["stability"] is not None and (r["stats"] or {}).get("via_replan")
                ]
                entry["stability_via_replan"] = _mean(via)
                entry["cases_via_replan"] = len(via)
            thesis = THESIS_STABILITY.get((domain, variant))
            if thesis is not None:
                entry["thesis_stability"] = {"flex-rr": thesis[0], "flex-replan": thesis[1]}.get(config)
            per_config[config] = entry
            table.append(entry)
        rr, rp = per_config.get("flex-rr"), per_config.get("flex-replan")
        if rr is not None and rp is not None:
            thesis = THESIS_STABILITY.get((domain, variant))
            ratio = None
            if rr["median_repair_cpu_s"] and rp["median_repair_cpu_s"] is not None:
                ratio = rp["median_repair_cpu_s"] / rr["median_repair_cpu_s"]
            checks.append(
                {
                    "group": _group_label(domain, variant),
                    "flex_rr_competence_100": rr["competence"] == 1.0,
                    "stability_at_least_thesis": None
                    if thesis is None or rr["mean_stability"] is None
                    else rr["mean_stability"] >= thesis[0],
                    "stability_above_flex_replan": None
                    if rr["mean_stability"] is None or rp["mean_stability"] is None
                    else rr["mean_stability"] > rp["mean_stability"],
                    "cpu_ratio_replan_over_rr": ratio,
                    "cpu_10x_lower": None if ratio is None else ratio >= 10,
                    "thesis_competence": THESIS_COMPETENCE.get((domain, variant)),
                }
            )
    columns = [
        ("group", "domain"),
        ("config", "config"),
        ("cases", "cases"),
        ("competence", "competence"),
        ("repairs", "repairs"),
        ("median_repair_cpu_s", "median repair CPU s"),
        ("median_case_cpu_s", "median case CPU s"),
        ("mean_stability", "stability"),
        ("thesis_stability", "thesis (T. 7.1)"),
        ("stability_via_replan", "via replan"),
        ("unreachable_failures", "failed: goal unreachable"),
    ]
    check_columns = [
        ("group", "domain"),
        ("flex_rr_competence_100", "FLEX-RR 100 %"),
        ("stability_at_least_thesis", "stability ≥ thesis"),
        ("stability_above_flex_replan", "stability > FLEX-REPLAN"),
        ("cpu_ratio_replan_over_rr", "median CPU REPLAN / RR"),
        ("cpu_10x_lower", "≥ 10×"),
    ]
    return {
        "campaign": "competence",
        "tables": [
            {"title": "§7.2 competence, repair CPU and stability", "columns": columns, "rows": table},
            {"title": "§7.2 targets", "columns": check_columns, "rows": checks},
        ],
    }


def _scaling_summary(campaign: str, rows: list[dict[str, Any]], budget_scale: float) -> dict[str, Any]:
    optimise = campaign == "optimise"
    table = []
    for domain, config in sorted({(r["domain"], r["config"]) for r in rows}):
        mine = [r for r in rows if r["domain"] == domain and r["config"] == config]
        classes = LENGTH_CLASSES.get(domain, ((1, 10**9),))
        for lo, hi in (*classes, (classes[-1][1] + 1, 10**9), (0, 10**9)):
            group = [r for r in mine if lo <= (r["plan_length"] or 0) <= hi]
            if not group or (lo == 0 and len(group) == 0):
                continue
            counts = Counter(bucket(r, optimise) for r in group)
            label = "all" if lo == 0 else (f"{lo}-{hi}" if hi < 10**9 else f"{lo}+")
            entry: dict[str, Any] = {
                "domain": domain,
                "backend": config,
                "length": label,
                "cases": len(group),
                **{name: counts[name] / len(group) for name, _ in BUCKETS},
                "failure": counts["failure"] / len(group),
            }
            if lo == 0:
                entry["outcomes"] = dict(Counter(r["outcome"] for r in group))
                entry["median_cpu_s"] = _median([float(r["cpu_s"]) for r in group if r["cpu_s"] is not None])
                entry["mean_variables"] = _mean([float(r["variables"]) for r in group if r["variables"]])
                entry["mean_constraints"] = _mean(
                    [float(r["constraints"]) for r in group if r["constraints"]]
                )
                if optimise:
                    entry["proven_optimal"] = sum(1 for r in group if r.get("optimal"))
            table.append(entry)
    columns = [
        ("domain", "domain"),
        ("backend", "backend"),
        ("length", "DMAP length"),
        ("cases", "cases"),
        *((name, f"≤{limit:g} s") for name, limit in BUCKETS),
        ("failure", "failure"),
        ("median_cpu_s", "median CPU s"),
    ]
    title = (
        "§7.4 optimisation: optimum proven, by CPU time" if optimise else "§7.3 scaling: answered by CPU time"
    )
    note = f" (budgets × {budget_scale:g}: failure = no answer within them)" if budget_scale != 1.0 else ""
    return {"campaign": campaign, "tables": [{"title": title + note, "columns": columns, "rows": table}]}


def _kernel_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    table = []
    for variant in sorted({r["variant"] for r in rows}, key=lambda v: (v != "normal", v)):
        mine = [r for r in rows if r["variant"] == variant]
        needing = {r["case_id"] for r in mine if (r["stats"] or {}).get("failed_at") is not None}
        scratch_cpu = {
            r["case_id"]: r["cpu_s"] for r in mine if r["config"] == "scratch" and r["outcome"] == "solved"
        }
        for config in ("kernel", "scratch"):
            rs = [r for r in mine if r["config"] == config and r["case_id"] in needing]
            if not rs:
                continue
            ok = [r for r in rs if r["outcome"] == "solved"]
            cpus = [float(r["cpu_s"]) for r in ok if r["cpu_s"] is not None]
            entry: dict[str, Any] = {
                "variant": variant,
                "config": config,
                "cases": len([r for r in mine if r["config"] == config]),
                "repaired_cases": len(rs),
                "solved": len(ok),
                "median_cpu_s": _median(cpus),
                "max_cpu_s": max(cpus) if cpus else None,
                "under_1s": sum(1 for c in cpus if c < 1.0),
                "mean_repair_length": _mean(
                    [float((r["stats"] or {}).get("repair_length") or 0) for r in ok]
                ),
            }
            if config == "kernel":
                entry["patched"] = sum(1 for r in ok if (r["stats"] or {}).get("status") == "patched")
                entry["faster_than_scratch"] = sum(
                    1
                    for r in ok
                    if r["case_id"] in scratch_cpu and float(r["cpu_s"]) < float(scratch_cpu[r["case_id"]])
                )
            table.append(entry)
    columns = [
        ("variant", "domain"),
        ("config", "config"),
        ("repaired_cases", "needed repair"),
        ("solved", "solved"),
        ("patched", "patched"),
        ("faster_than_scratch", "faster than scratch"),
        ("median_cpu_s", "median CPU s"),
        ("max_cpu_s", "max CPU s"),
        ("under_1s", "< 1 s"),
        ("mean_repair_length", "mean plan length"),
    ]
    return {
        "campaign": "kernel-replanning",
        "tables": [
            {
                "title": "§8.5 kernel replanning vs replanning from scratch (thesis: kernel always < 1 s, "
                "never slower; lengths similar)",
                "columns": columns,
                "rows": table,
            }
        ],
    }
