"""What the figures plot, computed from the rows: rates, histograms, stability means, bucket shares.

Pure functions of :class:`~flexrr.figures.query.Run` rows. Each quantity a
figure or the report compares with the thesis is also a *metric*, a float
under a key such as ``competence/zenotravel/flex-rr`` (see :func:`metrics`);
the thesis' stated values (:mod:`flexrr.figures.thesis`) use the same keys.
"""

from __future__ import annotations

import math
import re
import statistics
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from flexrr.experiment.campaign import ANSWERED
from flexrr.figures.query import CampaignData, Run
from flexrr.figures.thesis import BUCKETS, CPU_INTERVALS_S, GROUPS, LENGTH_CLASSES

#: Outcomes of a competence row that count as a repaired case.
COMPETENCE_SUCCESS = frozenset({"success"})
#: Outcome of a kernel-replanning row that counts as a repair.
KERNEL_SOLVED = "solved"


# ---------------------------------------------------------------- competence (§7.2)


def group_of(run: Run) -> str:
    """The §7.2 test set of a row: the domain, with the Rover split into ``rover-medium``/``rover-hard``."""
    if run.domain == "rover":
        return f"rover-{run.variant or 'medium'}"
    return run.domain


def in_group(runs: Iterable[Run], group: str, config: str | None = None) -> list[Run]:
    """The rows of one §7.2 test set (and configuration, when given)."""
    return [r for r in runs if group_of(r) == group and (config is None or r.config == config)]


@dataclass(frozen=True, slots=True)
class Rate:
    """``successes`` out of ``total`` cases."""

    successes: int
    total: int

    @property
    def value(self) -> float | None:
        """The fraction, or ``None`` for no cases."""
        return self.successes / self.total if self.total else None


def competence(runs: Sequence[Run], group: str, config: str) -> Rate:
    """The share of cases of a test set that a configuration repaired (§7.2's competence)."""
    rows = in_group(runs, group, config)
    return Rate(sum(r.outcome in COMPETENCE_SUCCESS for r in rows), len(rows))


def cpu_histogram(runs: Sequence[Run], group: str, config: str) -> list[int]:
    """Repaired cases per CPU-time interval of :data:`CPU_INTERVALS_S`, then the cases not repaired.

    A case's time is its total repair CPU time (``cpu_s``); a repaired case
    beyond the last edge counts as not repaired within the budget, as in
    Fig. 7.3 ("not solved within 200s").
    """
    counts = [0] * (len(CPU_INTERVALS_S) + 1)
    for r in in_group(runs, group, config):
        counts[_interval(r)] += 1
    return counts


def _interval(run: Run) -> int:
    seconds = run.seconds
    if run.outcome not in COMPETENCE_SUCCESS or seconds is None:
        return len(CPU_INTERVALS_S)
    for i, edge in enumerate(CPU_INTERVALS_S):
        if seconds <= edge:
            return i
    return len(CPU_INTERVALS_S)


def interval_labels() -> list[str]:
    """Labels of the CPU-time intervals of :func:`cpu_histogram`: ``0-50 ms``, ``0.1-1 s``, …, ``not solved``."""
    labels: list[str] = []
    low = 0.0
    for edge in CPU_INTERVALS_S:
        if edge <= 0.1:
            labels.append(f"{low * 1000:g}-{edge * 1000:g} ms")
        else:
            labels.append(f"{low:g}-{edge:g} s")
        low = edge
    return [*labels, "not solved"]


def solved_within(runs: Sequence[Run], group: str, config: str, seconds: float) -> float | None:
    """The share of a test set's cases repaired in at most ``seconds`` of CPU time."""
    rows = in_group(runs, group, config)
    if not rows:
        return None
    done = [
        r for r in rows if r.outcome in COMPETENCE_SUCCESS and r.seconds is not None and r.seconds <= seconds
    ]
    return len(done) / len(rows)


def repair_times(runs: Iterable[Run]) -> list[float]:
    """The CPU time of every repair of the rows, in order; a row killed at its limit counts as one repair of ∞.

    A row without a per-repair list (an error) contributes its total
    ``cpu_s`` when it made repairs, and nothing otherwise.
    """
    times: list[float] = []
    for r in runs:
        if r.outcome == "timeout":
            times.extend(r.repair_cpu or ())
            times.append(math.inf)
        elif r.repair_cpu:
            times.extend(r.repair_cpu)
        elif r.cpu_s is not None and (r.repairs or 0) > 0:
            times.append(r.cpu_s)
    return times


def median_repair_cpu(runs: Sequence[Run], group: str, config: str) -> float | None:
    """The median CPU time of one repair (ReCon or Replan call chain) of a configuration on a test set."""
    times = repair_times(in_group(runs, group, config))
    return statistics.median(times) if times else None


@dataclass(frozen=True, slots=True)
class Mean:
    """A mean over ``n`` values (``None`` when ``n`` is 0)."""

    value: float | None
    n: int


def _mean(values: Sequence[float]) -> Mean:
    return Mean(statistics.fmean(values) if values else None, len(values))


def stability(runs: Sequence[Run], group: str, row: str) -> Mean:
    """A Table 7.1 cell: the mean stability of the repaired plans of one row and test set.

    Rows: ``flex-rr``, ``flex-replan`` (every repaired case of that
    configuration), ``via-replan`` (the FLEX-RR cases whose repair invoked
    the Replan at least once).
    """
    config = "flex-rr" if row == "via-replan" else row
    values = [
        r.stability
        for r in in_group(runs, group, config)
        if r.outcome in COMPETENCE_SUCCESS
        and r.stability is not None
        and (row != "via-replan" or (r.replans or 0) > 0)
    ]
    return _mean(values)


# ---------------------------------------------------------------- scaling and optimisation (§7.3, §7.4)


def length_classes(domain: str) -> tuple[tuple[int, int], ...]:
    """The §7.3 DMAP-length classes of a domain (one open class for a domain the thesis did not scale)."""
    return LENGTH_CLASSES.get(domain, ((0, 10**9),))


def class_labels(domain: str, runs: Iterable[Run] = ()) -> list[str]:
    """Labels of the length classes, plus ``> N`` when some row is longer than the thesis' longest class."""
    classes = length_classes(domain)
    labels = [f"{lo}-{hi}" for lo, hi in classes]
    if any(_class(domain, r.plan_length) == len(classes) for r in runs):
        labels.append(f"> {classes[-1][1]}")
    return labels


def _class(domain: str, length: int | None) -> int:
    classes = length_classes(domain)
    n = length or 0
    for i, (_, hi) in enumerate(classes):
        if n <= hi:
            return i
    return len(classes)


def succeeded(run: Run) -> bool:
    """Whether a scaling or optimisation row is a success in the thesis' sense.

    §7.3: any answer (a reconfiguration, or a proof that none exists). §7.4:
    the answer must be proven optimal, so a best-found reconfiguration is a
    failure; a proof that no reconfiguration exists is a complete answer.
    """
    if run.outcome not in ANSWERED:
        return False
    if run.campaign != "optimise" or run.outcome == "infeasible":
        return True
    return run.optimal is True


def bucket_of(run: Run) -> int:
    """The §7.3 performance interval of a row: 0 very fast … 4 very slow, 5 failure (no answer, or > 60 s)."""
    seconds = run.seconds
    if not succeeded(run) or seconds is None:
        return len(BUCKETS)
    for i, (_, limit) in enumerate(BUCKETS):
        if seconds <= limit:
            return i
    return len(BUCKETS)


def bucket_shares(runs: Sequence[Run], domain: str, backend: str) -> list[list[float]]:
    """For each length class (rows of the result), the share of its cases in each of the six buckets."""
    rows = [r for r in runs if r.domain == domain and r.config == backend]
    n_classes = len(class_labels(domain, rows))
    counts = [[0] * (len(BUCKETS) + 1) for _ in range(n_classes)]
    for r in rows:
        counts[_class(domain, r.plan_length)][bucket_of(r)] += 1
    return [[c / sum(row) if sum(row) else 0.0 for c in row] for row in counts]


def class_sizes(runs: Sequence[Run], domain: str, backend: str) -> list[int]:
    """The number of cases in each length class."""
    rows = [r for r in runs if r.domain == domain and r.config == backend]
    sizes = [0] * len(class_labels(domain, rows))
    for r in rows:
        sizes[_class(domain, r.plan_length)] += 1
    return sizes


def overall_shares(runs: Sequence[Run], domain: str, backend: str) -> list[float] | None:
    """The share of all of a domain's cases in each bucket (``None`` without cases)."""
    rows = [r for r in runs if r.domain == domain and r.config == backend]
    if not rows:
        return None
    counts = [0] * (len(BUCKETS) + 1)
    for r in rows:
        counts[bucket_of(r)] += 1
    return [c / len(rows) for c in counts]


def domains_of(runs: Iterable[Run]) -> list[str]:
    """The domains that have rows, in the order they first appear."""
    return list(dict.fromkeys(r.domain for r in runs))


# ---------------------------------------------------------------- kernel replanning (§8.5)

_PROBLEM = re.compile(r"(?:^|-)(p\d+)(?:-|$)")


def problem_of(run: Run) -> str:
    """The IPC problem a §8.5 row repairs (``p14`` from ``zeno-normal-p14-l0.1``); 5 noise amounts share one."""
    m = _PROBLEM.search(run.case_id)
    if m:
        return m.group(1)
    if run.size is not None:
        return f"p{run.size}"
    return run.case_id


def _problem_order(problem: str) -> tuple[int, str]:
    digits = re.sub(r"\D", "", problem)
    return (int(digits) if digits else 10**9, problem)


def problems(runs: Iterable[Run], variant: str) -> list[str]:
    """The problems of one §8.5 variant, in numeric order (the x-axis of Figs. 8.1-8.4)."""
    return sorted({problem_of(r) for r in runs if r.variant == variant}, key=_problem_order)


@dataclass(frozen=True, slots=True)
class KernelPoint:
    """One problem of a §8.5 figure under one configuration: means over its solved noise instances."""

    problem: str
    cpu: Mean
    length: Mean
    unsolved: int
    cpus: tuple[float, ...]


def kernel_points(runs: Sequence[Run], variant: str, config: str) -> list[KernelPoint]:
    """For each problem, the mean replanning CPU time and mean repaired-plan length of the solved instances."""
    out: list[KernelPoint] = []
    for problem in problems(runs, variant):
        rows = [r for r in runs if r.variant == variant and r.config == config and problem_of(r) == problem]
        solved = [r for r in rows if r.outcome == KERNEL_SOLVED]
        cpus = [r.seconds for r in solved if r.seconds is not None]
        lengths = [float(r.final_length) for r in solved if r.final_length is not None]
        out.append(KernelPoint(problem, _mean(cpus), _mean(lengths), len(rows) - len(solved), tuple(cpus)))
    return out


def kernel_mean(runs: Sequence[Run], variant: str, config: str, what: str) -> float | None:
    """The mean over problems of the per-problem means (``what``: ``cpu`` or ``length``), as the figures plot."""
    means = [getattr(p, what).value for p in kernel_points(runs, variant, config)]
    values = [m for m in means if m is not None]
    return statistics.fmean(values) if values else None


# ---------------------------------------------------------------- metrics


def _put(out: dict[str, float], key: str, value: float | None) -> None:
    if value is not None:
        out[key] = value


def competence_metrics(runs: Sequence[Run]) -> dict[str, float]:
    """Metrics of §7.2: competence, CPU-time shares, median repair CPU, Table 7.1 stability."""
    out: dict[str, float] = {}
    configs = dict.fromkeys(r.config for r in runs)
    for group, _ in GROUPS:
        for config in configs:
            _put(out, f"competence/{group}/{config}", competence(runs, group, config).value)
            hist = cpu_histogram(runs, group, config)
            total = sum(hist)
            if total:
                out[f"unsolved/{group}/{config}"] = hist[-1] / total
            for edge in CPU_INTERVALS_S:
                _put(out, f"solved-within/{group}/{config}/{edge}", solved_within(runs, group, config, edge))
            _put(out, f"median-repair-cpu/{group}/{config}", median_repair_cpu(runs, group, config))
        for row in ("flex-rr", "flex-replan", "via-replan"):
            _put(out, f"stability/{group}/{row}", stability(runs, group, row).value)
    return out


def bucket_metrics(campaign: str, runs: Sequence[Run]) -> dict[str, float]:
    """Metrics of §7.3/§7.4: the share of each length class (and of all cases) in each bucket, per backend."""
    out: dict[str, float] = {}
    for domain in domains_of(runs):
        for backend in dict.fromkeys(r.config for r in runs if r.domain == domain):
            sizes = class_sizes(runs, domain, backend)
            for k, shares in enumerate(bucket_shares(runs, domain, backend)):
                if sizes[k]:
                    for b, share in enumerate(shares):
                        out[f"{campaign}-bucket/{domain}/{backend}/{k}/{b}"] = share
            for b, share in enumerate(overall_shares(runs, domain, backend) or ()):
                out[f"{campaign}-bucket/{domain}/{backend}/all/{b}"] = share
    return out


def kernel_metrics(runs: Sequence[Run]) -> dict[str, float]:
    """Metrics of §8.5: mean CPU time and plan length per variant and configuration, and the worst CPU time."""
    out: dict[str, float] = {}
    for variant in dict.fromkeys(r.variant for r in runs):
        for config in dict.fromkeys(r.config for r in runs if r.variant == variant):
            _put(out, f"kernel-cpu/{variant}/{config}", kernel_mean(runs, variant, config, "cpu"))
            _put(out, f"kernel-length/{variant}/{config}", kernel_mean(runs, variant, config, "length"))
            cpus = [c for p in kernel_points(runs, variant, config) for c in p.cpus]
            if cpus:
                out[f"kernel-max-cpu/{variant}/{config}"] = max(cpus)
        _put(out, f"kernel-faster/{variant}", kernel_faster(runs, variant))
    return out


def kernel_faster(runs: Sequence[Run], variant: str) -> float | None:
    """The share of a variant's problems where kernel replanning's mean CPU time is below scratch's.

    Only problems where both have a solved instance count; ``None`` when there is none.
    """
    kernel = {p.problem: p.cpu.value for p in kernel_points(runs, variant, "kernel")}
    scratch = {p.problem: p.cpu.value for p in kernel_points(runs, variant, "scratch")}
    pairs = [(k, scratch[p]) for p, k in kernel.items() if k is not None and scratch.get(p) is not None]
    if not pairs:
        return None
    return sum(k < s for k, s in pairs if s is not None) / len(pairs)


def metrics(data: Mapping[str, CampaignData]) -> dict[str, float]:
    """Every metric the thesis comparison uses, from whichever campaigns the database holds."""
    out: dict[str, float] = {}
    for campaign, d in data.items():
        if campaign == "competence":
            out.update(competence_metrics(d.runs))
        elif campaign in ("scaling", "optimise"):
            out.update(bucket_metrics(campaign, d.runs))
        elif campaign == "kernel-replanning":
            out.update(kernel_metrics(d.runs))
    return out


# ---------------------------------------------------------------- sample sizes


def _cases(runs: Sequence[Run], key: str) -> int:
    """How many cases (rows) a metric key of :func:`metrics` is computed from."""
    kind, *parts = key.split("/")
    if kind in ("competence", "unsolved", "solved-within", "median-repair-cpu"):
        return len(in_group(runs, parts[0], parts[1]))
    if kind == "stability":
        return stability(runs, parts[0], parts[1]).n
    if kind.endswith("-bucket"):
        domain, backend, klass = parts[0], parts[1], parts[2]
        sizes = class_sizes(runs, domain, backend)
        return sum(sizes) if klass == "all" else sizes[int(klass)] if int(klass) < len(sizes) else 0
    if kind in ("kernel-cpu", "kernel-length", "kernel-max-cpu"):
        return sum(
            r.variant == parts[0] and r.config == parts[1] and r.outcome == KERNEL_SOLVED for r in runs
        )
    if kind == "kernel-faster":
        return len(problems(runs, parts[0]))
    return 0


def sample_sizes(data: Mapping[str, CampaignData], keys: Iterable[str]) -> dict[str, int]:
    """The number of cases behind each metric key (the key's campaign read from its kind)."""
    campaign_of = {"competence": "competence", "unsolved": "competence", "solved-within": "competence"}
    campaign_of |= {"median-repair-cpu": "competence", "stability": "competence"}
    out: dict[str, int] = {}
    for key in keys:
        kind = key.split("/", 1)[0]
        campaign = campaign_of.get(kind) or (
            kind.removesuffix("-bucket") if kind.endswith("-bucket") else "kernel-replanning"
        )
        d = data.get(campaign)
        out[key] = _cases(d.runs, key) if d is not None else 0
    return out
