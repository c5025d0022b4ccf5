"""The planner bench's IPC-2023 suite: dataset discovery, the shipped copies, the virtual portfolio, the targets."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from flexrr.experiment import planner_bench as pb
from flexrr.experiment import planner_report as report

LEVEL2 = "(define (domain d) ; a (:process p) in a comment does not count\n (:action a :parameters ()))"
DURATIVE = "(define (domain t) (:durative-action go :parameters () :duration (= ?duration 1)))"
PROCESS = "(define (domain q) (:process flow :parameters ()))"


def _dataset(root: Path) -> Path:
    for name, text, numbers in (
        ("alpha", LEVEL2, (1, 2, 10)),
        ("beta", DURATIVE, (1,)),
        ("gamma", PROCESS, (1,)),
    ):
        (root / name / "instances").mkdir(parents=True)
        (root / name / "domain.pddl").write_text(text)
        for n in numbers:
            (root / name / "instances" / f"pfile{n}.pddl").write_text(f"(define (problem {name}{n}))")
    (root / "notes").mkdir()  # no domain.pddl: not a domain
    (root / "README.md").write_text("not a domain")
    return root


def test_the_dataset_is_discovered_and_level_2_checked(tmp_path: Path) -> None:
    domains = pb.dataset_domains(_dataset(tmp_path))
    assert [d.name for d in domains] == ["alpha", "beta", "gamma"]
    alpha, beta, gamma = domains
    assert alpha.excluded == "" and [n for n, _ in alpha.problems] == [1, 2, 10]
    assert ":durative-action" in beta.excluded and ":process" in gamma.excluded
    cases = pb.dataset_cases(domains, (), [1, 10, 3], 20.0)
    assert [(c.group, c.domain, c.problem) for c in cases] == [
        ("ipc2023", "alpha", "p01"),
        ("ipc2023", "alpha", "p10"),
    ]
    assert cases[1].problem_text == "(define (problem alpha10))" and str(cases[1].meta.file).endswith(
        "pfile10.pddl"
    )
    with pytest.raises(ValueError, match="no domain 'delta'"):
        pb.dataset_cases(domains, ("delta",), [1], 20.0)
    with pytest.raises(ValueError, match=r"not PDDL 2\.1 level 2"):
        pb.dataset_cases(domains, ("beta",), [1], 20.0)


def test_a_missing_or_empty_dataset_says_how_to_get_it(tmp_path: Path) -> None:
    for root in (tmp_path / "absent", tmp_path):
        with pytest.raises(ValueError, match=re.escape(f"git clone {pb.IPC2023_URL}")):
            pb.dataset_domains(root)


def test_dataset_selection() -> None:
    rest, chosen = pb.dataset_selection(["ipc", "ipc2023"])
    assert rest == ["ipc", *pb.IPC2023_SHARED] and chosen == ()
    assert pb.dataset_selection(["ipc2023:sugar", "gen-rover"]) == (["gen-rover"], ("sugar",))
    assert pb.dataset_selection(["ipc"]) == (["ipc"], None)
    assert pb.problem_sets(["counters-ipc2023"]) == (["counters-ipc2023"], [])


def _case(domain: str, problem: str, text: str = "", group: str = "ipc2023") -> pb.Case:
    return pb.Case(group, domain, problem, f"(domain {text or domain})", f"(problem {problem})", 20.0)


def _run(domain: str, problem: str, planner: str, time_s: float | None, length: int | None = 10) -> pb.Run:
    outcome = "solved" if time_s is not None else "timeout"
    return pb.Run(domain, problem, planner, outcome, time_s, length if time_s is not None else None, 20.0)


def test_the_shipped_copies_reuse_the_dataset_runs() -> None:
    cases = pb.mark_duplicates(
        [_case("counters", "p01"), _case("counters-ipc2023", "p01", "counters"), _case("x", "p01")]
    )
    assert (
        cases[1].meta.same_as == "counters/p01@20s" and cases[0].meta.same_as is cases[2].meta.same_as is None
    )
    runs = pb.with_duplicates(
        [_run("counters", "p01", "builtin", 1.5), _run("x", "p01", "builtin", None)], cases
    )
    copied = [r for r in runs if r.domain == "counters-ipc2023"]
    assert [(r.planner, r.problem, r.time_s) for r in copied] == [("builtin", "p01", 1.5)]


PLANNERS = ("builtin", "enhsp", "enhsp-sat-hadd")

# per problem: builtin, enhsp, enhsp-sat-hadd times (None: not solved). Each config solves 2 of 3 in "a",
# their per-problem best all 3; builtin solves 2 there and 3 of 3 in "b".
TIMES = {
    ("a", "p01"): (1.0, 4.0, None),
    ("a", "p02"): (2.0, None, 1.0),
    ("a", "p03"): (None, 3.0, 8.0),
    ("b", "p01"): (1.0, 2.0, 2.0),
    ("b", "p02"): (1.0, None, None),
    ("b", "p03"): (1.0, None, None),
}


def _synthetic(times: dict[tuple[str, str], tuple[float | None, ...]]) -> tuple[list[pb.Case], list[pb.Run]]:
    cases = [_case(d, p) for d, p in times]
    runs = [
        _run(d, p, planner, t)
        for (d, p), ts in times.items()
        for planner, t in zip(PLANNERS, ts, strict=True)
    ]
    return cases, runs


def _verdicts(summary: report.PlannerSummary) -> dict[str, report.Verdict]:
    checks = report.ipc2023_checks(summary, PLANNERS)
    return {t.text.split(":")[0]: t.verdict for t in checks if t.verdict is not report.Verdict.INFO}


def test_the_virtual_portfolio_is_the_per_problem_best() -> None:
    cases, runs = _synthetic(TIMES)
    summary = report.summarise(runs, cases, PLANNERS)
    assert summary.columns == (*PLANNERS, pb.PORTFOLIO)
    rows = {r.domain: r for r in [*summary.per_domain, *summary.totals]}
    assert [rows["a"].coverage[p] for p in summary.columns] == [2, 2, 2, 3]
    assert rows["total ipc2023"].coverage == {
        "builtin": 5,
        "enhsp": 3,
        "enhsp-sat-hadd": 3,
        pb.PORTFOLIO: 4,
    }
    # where both solved, the portfolio's time is the fastest configuration's: a/p01 4.0, a/p02 1.0, b/p01 2.0
    versus = rows["total ipc2023"].versus[pb.PORTFOLIO]
    assert versus.both_solved == 3
    assert versus.time_ratio_geomean == pytest.approx((4.0 / 1.0 * 1.0 / 2.0 * 2.0 / 1.0) ** (1 / 3))
    best = report.portfolio_run(
        [_run("a", "p02", "enhsp", 5.0, 7), _run("a", "p02", "enhsp-sat-hadd", 1.0, 9)]
    )
    assert (best.outcome, best.time_s, best.length, best.reason) == ("solved", 1.0, 9, "by enhsp-sat-hadd")


def test_the_ipc2023_targets_can_be_missed() -> None:
    cases, runs = _synthetic(TIMES)
    verdicts = _verdicts(report.summarise(runs, cases, PLANNERS))
    # a: builtin 2 >= best config 2 (met); total: builtin 5 >= portfolio 4 (met)
    assert verdicts["IPC-2023 a"] is report.Verdict.MET and verdicts["IPC-2023 total"] is report.Verdict.MET
    worse = {**TIMES, ("a", "p02"): (None, None, 1.0)}  # builtin 1/3 in a: below each configuration's 2
    cases, runs = _synthetic(worse)
    verdicts = _verdicts(report.summarise(runs, cases, PLANNERS))
    assert verdicts["IPC-2023 a"] is report.Verdict.MISSED and verdicts["IPC-2023 b"] is report.Verdict.MET
    # total: builtin 4 vs portfolio 4 met; one more loss in b and builtin 3 < 4 misses it though b stays >= each config
    cases, runs = _synthetic({**worse, ("b", "p03"): (None, None, None)})
    summary = report.summarise(runs, cases, PLANNERS)
    assert _verdicts(summary)["IPC-2023 total"] is report.Verdict.MISSED
    assert report.missed(summary, PLANNERS) and report.Verdict.MISSED.value in " ".join(
        report.targets(summary, PLANNERS)
    )


def test_a_domain_flexrr_cannot_load_misses_its_target_and_an_invalid_plan_misses_validity() -> None:
    cases, runs = _synthetic({("c", "p01"): (None, None, None)})
    runs = [pb.Run(r.domain, r.problem, r.planner, "error", 0.01, None, 20.0) for r in runs]
    runs[0] = pb.Run("c", "p01", "builtin", "invalid", 0.5, 3, 20.0)
    summary = report.summarise(runs, cases, PLANNERS)
    verdicts = _verdicts(summary)
    assert verdicts["IPC-2023"] is report.Verdict.MISSED  # "IPC-2023: 1 invalid built-in plan(s)"
    runs[0] = pb.Run("c", "p01", "enhsp", "invalid", 0.5, 3, 20.0)
    runs[1] = pb.Run("c", "p01", "builtin", "timeout", 20.0, None, 20.0)
    assert (
        _verdicts(report.summarise(runs, cases, PLANNERS))["IPC-2023"] is report.Verdict.MET
    )  # ENHSP's: a figure
    cases, runs = _synthetic({("c", "p01"): (None, None, None)})
    runs = [pb.Run(r.domain, r.problem, r.planner, "error", 0.01, None, 20.0) for r in runs]
    summary = report.summarise(runs, cases, PLANNERS)
    assert _verdicts(summary)["IPC-2023 c"] is report.Verdict.MISSED  # 0 >= 0, but nothing was loaded
    assert "(not loaded)" in report.markdown_table(summary, PLANNERS)


def test_the_markdown_table_has_a_row_per_domain_and_the_total() -> None:
    cases, runs = _synthetic(TIMES)
    table = report.markdown_table(report.summarise(runs, cases, PLANNERS), PLANNERS).splitlines()
    assert table[0].startswith("| domain | n | `builtin` | `enhsp` | `enhsp-sat-hadd` | `enhsp-best` |")
    assert table[2].startswith("| a | 3 | 2 | 2 | 2 | 3 |") and table[3].startswith(
        "| b | 3 | 3 | 1 | 1 | 1 |"
    )
    assert table[4].startswith("| **total ipc2023** | **6** | **5** | **3** | **3** | **4** |")
