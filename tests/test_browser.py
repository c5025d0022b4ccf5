"""The pages flexrr writes, loaded in headless Chromium: the demo's run report and the campaign page."""

from __future__ import annotations

from pathlib import Path

import pytest

from browser import check_resources, load
from conftest import benchmarks, run_cli
from test_campaign_page import add_tight_suite
from test_figures import make_db
from test_report import page_data


def test_the_demo_report_in_a_browser(tmp_path: Path) -> None:
    code, _, err = run_cli("demo", "--out", str(tmp_path / "demo"))
    assert code == 0, err
    page = tmp_path / "demo" / "report.html"
    loaded = load(page, tmp_path)
    check_resources(loaded, page)
    data = page_data(page.read_text())
    plots = loaded.check["plots"]
    # one plot per bounded fluent, named by its fluent and its bounds, with the impasses at steps 1 and 2
    assert [p["fluent"] for p in plots] == [f["fluent"] for f in data["fluents"]]
    power = next(p for p in plots if p["fluent"] == "(power r1)")
    assert (
        power["bounds"] == ["(> (power r1) 300)"]
        and "(power r1)" in power["title"]
        and "300" in power["title"]
    )
    assert "goal (> (power r1) 300)" in power["labels"] and "observed (power r1)" in power["labels"]
    time = next(p for p in plots if p["fluent"] == "(time)")
    assert time["bounds"] == ["(< (time) 50)"]
    for p in plots:
        assert p["markers"] == [1.0, 2.0] and p["impasses"] == "1 2"
        assert p["width"] > 300 and p["height"] > 100  # drawn, not collapsed
    assert loaded.check["title"].startswith("flexrr run: planetary-rover fig6-2")


def test_the_campaign_page_in_a_browser(tmp_path: Path) -> None:
    db = make_db(tmp_path / "results.sqlite", smoke=1)
    add_tight_suite(db)
    code, _, err = run_cli("figures", "--db", str(db), "-o", str(tmp_path / "figures"), "--smoke")
    assert code == 0, err
    page = tmp_path / "figures" / "index.html"
    loaded = load(page, tmp_path)
    check_resources(loaded, page)
    assert len(loaded.check["images"]) >= 10


@pytest.mark.slow
def test_the_page_of_the_four_real_smoke_campaigns_in_a_browser(tmp_path: Path) -> None:
    benchmarks()  # kernel-replanning reads the shared IPC problems
    db = tmp_path / "results.sqlite"
    for campaign in ("competence", "scaling", "optimise", "kernel-replanning"):
        code, _, err = run_cli("bench", campaign, "--smoke", "--db", str(db), "--quiet")
        assert code == 0, err
    code, _, err = run_cli("bench", "competence", "--suite", "tight", "--smoke", "--db", str(db), "--quiet")
    assert code == 0, err
    code, _, err = run_cli("figures", "--db", str(db), "--smoke", "-o", str(tmp_path / "figures"))
    assert code == 0, err
    page = tmp_path / "figures" / "index.html"
    loaded = load(page, tmp_path)
    check_resources(loaded, page)
    text = page.read_text()
    assert "Disagrees in direction" not in text  # two cases per test set: below the sample size, no verdict
    assert "<table class='suites'>" in text and str(tmp_path) not in text
