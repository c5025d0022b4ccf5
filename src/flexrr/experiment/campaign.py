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
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from flexrr.errors import UsageError
from flexrr.experiment.cases import CAMPAIGNS, KERNEL_CONFIGS, KERNEL_OVERHEAD, Job, Selection, jobs_for
from flexrr.experiment.row import CompetenceStats, KernelStats, RowOutcome, RunRow
from flexrr.experiment.store import Store, owner_id
from flexrr.experiment.tables import Cell, Summary, SummaryTable, TableRow


class Runner(Protocol):
    """Runs jobs somewhere and yields their rows as they end (local processes, a Dask cluster)."""

    def run(self, jobs: list[Job]) -> Iterable[RunRow]: ...

    def stop(self) -> None: ...


Progress = Callable[[RunRow, int, int], None]  # (row, done so far, total)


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
        and abs(previous.budget_scale - selection.scale) > 1e-12
        and store.done(campaign, selection.smoke)
    ):
        raise UsageError(
            f"{store.path} holds {campaign} rows run with budgets × {previous.budget_scale:g}, not "
            f"× {selection.scale:g}: use the same --budget-scale to resume, or another --db"
        )
    all_jobs = jobs if jobs is not None else jobs_for(campaign, selection)
    done = store.done(campaign, selection.smoke)
    todo = [j for j in all_jobs if j.key not in done]
    pending = bool(todo) or previous is None or previous.finished_at is None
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
            result.errors += row.outcome is RowOutcome.ERROR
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
ANSWERED = (RowOutcome.RECONFIGURED, RowOutcome.INFEASIBLE, RowOutcome.ALREADY_VALID)


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _mean(values: list[float]) -> float | None:
    return statistics.fmean(values) if values else None


def bucket(row: RunRow, optimise: bool) -> str:
    """The §7.3 bucket of a scaling row: by its solve CPU time, ``failure`` when not answered (optimum not proven)."""
    answered = row.outcome in ANSWERED
    if optimise and row.outcome is RowOutcome.RECONFIGURED and not row.optimal:
        answered = False
    if not answered or row.cpu_s is None:
        return "failure"
    for name, limit in BUCKETS:
        if row.cpu_s <= limit:
            return name
    return "failure"


def summarize(campaign: str, rows: list[RunRow], budget_scale: float = 1.0) -> Summary:
    """The campaign's figures as tables."""
    if campaign in ("competence", "competence-tight"):
        return _competence_summary(rows)
    if campaign in ("scaling", "optimise"):
        return _scaling_summary(campaign, rows, budget_scale)
    if campaign == "kernel-replanning":
        return _kernel_summary(rows)
    if campaign == "acts":
        from flexrr.experiment.acts import acts_summary

        return acts_summary(rows)
    return Summary(campaign)


def _group_label(domain: str, variant: str) -> str:
    return f"{domain} {variant}".strip()


def _competence_stats(row: RunRow) -> CompetenceStats | None:
    return row.stats if isinstance(row.stats, CompetenceStats) else None


def _unreachable(row: RunRow) -> bool:
    """A failure where the planner proved the goal unreachable from the observed state: no repair existed."""
    stats = _competence_stats(row)
    return (
        row.outcome is RowOutcome.FAILURE and stats is not None and stats.calls_of("replan", "unsolvable") > 0
    )


def _config_entry(domain: str, variant: str, config: str, rs: list[RunRow]) -> dict[str, Cell]:
    """One line of the §7.2 table: a configuration's competence, repair CPU and stability on a domain."""
    ok = [r for r in rs if r.outcome is RowOutcome.SUCCESS]
    repairs = [float(c) for r in rs for c in (r.repair_cpu or ())]
    entry: dict[str, Cell] = {
        "group": _group_label(domain, variant),
        "config": config,
        "cases": len(rs),
        "competence": len(ok) / len(rs),
        "outcomes": {str(k): n for k, n in Counter(r.outcome.value for r in rs).items()},
        "repairs": len(repairs),
        "median_repair_cpu_s": _median(repairs),
        "median_case_cpu_s": _median([float(r.cpu_s) for r in ok if r.cpu_s is not None]),
        "mean_stability": _mean([float(r.stability) for r in ok if r.stability is not None]),
    }
    if config != "flex-r":
        entry["unreachable_failures"] = sum(1 for r in rs if _unreachable(r))
    if config == "flex-rr":
        via = [
            float(r.stability)
            for r in ok
            if r.stability is not None and (stats := _competence_stats(r)) is not None and stats.via_replan
        ]
        entry["stability_via_replan"] = _mean(via)
        entry["cases_via_replan"] = len(via)
    thesis = THESIS_STABILITY.get((domain, variant))
    if thesis is not None:
        entry["thesis_stability"] = {"flex-rr": thesis[0], "flex-replan": thesis[1]}.get(config)
    return entry


def _number(cell: Cell) -> float | None:
    return float(cell) if isinstance(cell, int | float) and not isinstance(cell, bool) else None


def _competence_check(domain: str, variant: str, rr: Mapping[str, Cell], rp: Mapping[str, Cell]) -> TableRow:
    """The §7.2 targets on a domain: FLEX-RR's competence, its stability against the thesis and FLEX-REPLAN's."""
    thesis = THESIS_STABILITY.get((domain, variant))
    rr_cpu, rp_cpu = _number(rr["median_repair_cpu_s"]), _number(rp["median_repair_cpu_s"])
    rr_stability, rp_stability = _number(rr["mean_stability"]), _number(rp["mean_stability"])
    ratio = rp_cpu / rr_cpu if rr_cpu and rp_cpu is not None else None
    return {
        "group": _group_label(domain, variant),
        "flex_rr_competence_100": rr["competence"] == 1.0,
        "stability_at_least_thesis": None
        if thesis is None or rr_stability is None
        else rr_stability >= thesis[0],
        "stability_above_flex_replan": None
        if rr_stability is None or rp_stability is None
        else rr_stability > rp_stability,
        "cpu_ratio_replan_over_rr": ratio,
        "cpu_10x_lower": None if ratio is None else ratio >= 10,
        "thesis_competence": THESIS_COMPETENCE.get((domain, variant)),
    }


COMPETENCE_COLUMNS = (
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
)
COMPETENCE_CHECK_COLUMNS = (
    ("group", "domain"),
    ("flex_rr_competence_100", "FLEX-RR 100 %"),
    ("stability_at_least_thesis", "stability ≥ thesis"),
    ("stability_above_flex_replan", "stability > FLEX-REPLAN"),
    ("cpu_ratio_replan_over_rr", "median CPU REPLAN / RR"),
    ("cpu_10x_lower", "≥ 10×"),
)


def _competence_summary(rows: list[RunRow]) -> Summary:
    groups = sorted({(r.domain, r.variant) for r in rows}, key=lambda g: (g[0] != "zenotravel", g))
    table: list[TableRow] = []
    checks: list[TableRow] = []
    for domain, variant in groups:
        mine = [r for r in rows if r.domain == domain and r.variant == variant]
        per_config: dict[str, dict[str, Cell]] = {}
        for config in ("flex-rr", "flex-r", "flex-replan"):
            rs = [r for r in mine if r.config == config]
            if rs:
                per_config[config] = _config_entry(domain, variant, config, rs)
                table.append(per_config[config])
        rr, rp = per_config.get("flex-rr"), per_config.get("flex-replan")
        if rr is not None and rp is not None:
            checks.append(_competence_check(domain, variant, rr, rp))
    return Summary(
        "competence",
        (
            SummaryTable("§7.2 competence, repair CPU and stability", COMPETENCE_COLUMNS, tuple(table)),
            SummaryTable("§7.2 targets", COMPETENCE_CHECK_COLUMNS, tuple(checks)),
        ),
    )


def _scaling_entry(domain: str, config: str, group: list[RunRow], label: str, optimise: bool) -> TableRow:
    """One line of the §7.3/§7.4 table: the share of each bucket in a length class (``all``: with averages)."""
    counts = Counter(bucket(r, optimise) for r in group)
    entry: dict[str, Cell] = {
        "domain": domain,
        "backend": config,
        "length": label,
        "cases": len(group),
        **{name: counts[name] / len(group) for name, _ in BUCKETS},
        "failure": counts["failure"] / len(group),
    }
    if label == "all":
        entry["outcomes"] = {str(k): n for k, n in Counter(r.outcome.value for r in group).items()}
        entry["median_cpu_s"] = _median([float(r.cpu_s) for r in group if r.cpu_s is not None])
        entry["mean_variables"] = _mean([float(r.variables) for r in group if r.variables])
        entry["mean_constraints"] = _mean([float(r.constraints) for r in group if r.constraints])
        if optimise:
            entry["proven_optimal"] = sum(1 for r in group if r.optimal)
    return entry


def _scaling_summary(campaign: str, rows: list[RunRow], budget_scale: float) -> Summary:
    optimise = campaign == "optimise"
    table = []
    for domain, config in sorted({(r.domain, r.config) for r in rows}):
        mine = [r for r in rows if r.domain == domain and r.config == config]
        classes = LENGTH_CLASSES.get(domain, ((1, 10**9),))
        for lo, hi in (*classes, (classes[-1][1] + 1, 10**9), (0, 10**9)):
            group = [r for r in mine if lo <= (r.plan_length or 0) <= hi]
            if not group:
                continue
            label = "all" if lo == 0 else (f"{lo}-{hi}" if hi < 10**9 else f"{lo}+")
            table.append(_scaling_entry(domain, config, group, label, optimise))
    columns = (
        ("domain", "domain"),
        ("backend", "backend"),
        ("length", "DMAP length"),
        ("cases", "cases"),
        *((name, f"≤{limit:g} s") for name, limit in BUCKETS),
        ("failure", "failure"),
        ("median_cpu_s", "median CPU s"),
    )
    title = (
        "§7.4 optimisation: optimum proven, by CPU time" if optimise else "§7.3 scaling: answered by CPU time"
    )
    note = f" (budgets × {budget_scale:g}: failure = no answer within them)" if budget_scale != 1.0 else ""
    return Summary(campaign, (SummaryTable(title + note, columns, tuple(table)),))


def _kernel_stats(row: RunRow) -> KernelStats | None:
    return row.stats if isinstance(row.stats, KernelStats) else None


def _kernel_entry(variant: str, config: str, mine: list[RunRow], rs: list[RunRow]) -> TableRow:
    """One line of the §8.5 table: a configuration's repairs of the cases that needed one, on a domain."""
    scratch_cpu = {
        r.case_id: r.cpu_s
        for r in mine
        if r.config == "scratch" and r.outcome is RowOutcome.SOLVED and r.cpu_s is not None
    }
    ok = [r for r in rs if r.outcome is RowOutcome.SOLVED]
    cpus = [float(r.cpu_s) for r in ok if r.cpu_s is not None]
    entry: dict[str, Cell] = {
        "variant": variant,
        "config": config,
        "cases": len([r for r in mine if r.config == config]),
        "repaired_cases": len(rs),
        "solved": len(ok),
        "median_cpu_s": _median(cpus),
        "max_cpu_s": max(cpus) if cpus else None,
        "under_1s": sum(1 for c in cpus if c < 1.0),
        "mean_repair_length": _mean(
            [float((s.repair_length if (s := _kernel_stats(r)) is not None else None) or 0) for r in ok]
        ),
    }
    if config in ("kernel", "kernel+"):
        entry["patched"] = sum(1 for r in ok if (s := _kernel_stats(r)) is not None and s.status == "patched")
        entry["faster_than_scratch"] = sum(
            1
            for r in ok
            if r.case_id in scratch_cpu and r.cpu_s is not None and r.cpu_s < scratch_cpu[r.case_id]
        )
        entry["within_price"] = sum(
            1
            for r in rs
            if r.case_id in scratch_cpu
            and r.cpu_s is not None
            and r.cpu_s <= (1 + KERNEL_OVERHEAD) * scratch_cpu[r.case_id]
        )
    return entry


def _kernel_summary(rows: list[RunRow]) -> Summary:
    table = []
    for variant in sorted({r.variant for r in rows}, key=lambda v: (v != "normal", v)):
        mine = [r for r in rows if r.variant == variant]
        needing = {r.case_id for r in mine if (s := _kernel_stats(r)) is not None and s.failed_at is not None}
        for config in KERNEL_CONFIGS:
            rs = [r for r in mine if r.config == config and r.case_id in needing]
            if rs:
                table.append(_kernel_entry(variant, config, mine, rs))
    columns = (
        ("variant", "domain"),
        ("config", "config"),
        ("repaired_cases", "needed repair"),
        ("solved", "solved"),
        ("patched", "patched"),
        ("faster_than_scratch", "faster than scratch"),
        ("within_price", f"CPU ≤ scratch + {KERNEL_OVERHEAD * 100:g} %"),
        ("median_cpu_s", "median CPU s"),
        ("max_cpu_s", "max CPU s"),
        ("under_1s", "< 1 s"),
        ("mean_repair_length", "mean plan length"),
    )
    title = (
        "§8.5 kernel replanning vs replanning from scratch (thesis: kernel always < 1 s, "
        "never slower; lengths similar)"
    )
    return Summary("kernel-replanning", (SummaryTable(title, columns, tuple(table)),))
