"""The campaign page (``flexrr figures`` → index.html): sample sizes, no verdict on too few cases, nothing local."""

from __future__ import annotations

import re
import sqlite3
from pathlib import Path

from conftest import run_cli
from flexrr.figures.compare import MIN_CASES
from flexrr.figures.report import without_paths
from test_figures import make_db


def _page(tmp_path: Path, db: Path, *extra: str) -> str:
    code, _, err = run_cli("figures", "--db", str(db), "-o", str(tmp_path / "out"), *extra)
    assert code == 0, err
    return (tmp_path / "out" / "index.html").read_text()


def test_no_verdict_below_the_sample_size(tmp_path: Path) -> None:
    db = make_db(tmp_path / "small.sqlite", campaigns=("competence",))
    conn = sqlite3.connect(db)
    with conn:  # keep two zenotravel cases, and make FLEX-RR less stable than FLEX-REPLAN there
        conn.execute("DELETE FROM runs WHERE domain = 'zenotravel' AND size > 11")
        conn.execute("UPDATE runs SET stability = 0.1 WHERE config = 'flex-rr' AND domain = 'zenotravel'")
    conn.close()
    page = _page(tmp_path, db)
    assert "Disagrees in direction" not in page
    assert re.search(
        rf"Too few cases to judge \(n = [12], fewer than {MIN_CASES}\): the thesis \(Table 7.1\) claims FLEX-RR "
        r"keeps plans more stable than FLEX-REPLAN \(zenotravel\)",
        page,
    )
    # the other groups have enough cases: their verdicts stand, with n
    assert re.search(
        r"Agrees with the thesis \(Table 7.1\): FLEX-RR keeps plans more stable than FLEX-REPLAN "
        r"\(driverlog\); ours: .*?, n = \d+\.",
        page,
    )
    summary = page[page.index("id='summary'") : page.index("Where our numbers disagree")]
    assert summary.count("too few cases to judge") >= 3 and "<th>n</th>" in summary
    for n, verdict in re.findall(r"<td>(\d+)</td><td class='[^']*'>([^<]+)</td>", summary):
        if verdict in ("agrees", "disagrees in direction", "in range", "outside"):
            assert int(n) >= MIN_CASES, (n, verdict)


def test_the_page_names_no_local_path_or_tracker(tmp_path: Path) -> None:
    db = make_db(tmp_path / "results.sqlite", campaigns=("competence",), smoke=1)
    page = _page(tmp_path, db, "--smoke")
    assert str(tmp_path) not in page and "/work/" not in page and "issue #" not in page
    assert "##" not in page and "no value in the thesis" in page
    assert "Figs. 9.7, 9.8" in page and "Fig. 7.7" in page
    assert "<img src='fig9-7.png'" in page and "no <code>acts</code> campaign" in page
    assert without_paths("flexrr bench competence --db /tmp/a/b.sqlite --db=/x/y/c.sqlite") == (
        "flexrr bench competence --db b.sqlite --db=c.sqlite"
    )


def add_tight_suite(db: Path) -> None:
    """A copy of the competence rows as the tight suite, where FLEX-R fails the Rover (Hard) cases."""
    conn = sqlite3.connect(db)
    with conn:
        conn.execute(
            "INSERT INTO campaigns SELECT 'competence-tight', command || ' --suite tight', smoke, budget_scale, "
            "versions, started_at, finished_at, wall_s FROM campaigns WHERE campaign = 'competence'"
        )
        conn.execute("CREATE TEMP TABLE t AS SELECT * FROM runs WHERE campaign = 'competence'")
        conn.execute("UPDATE t SET campaign = 'competence-tight'")
        conn.execute(
            "UPDATE t SET outcome = 'failure', stability = NULL WHERE config = 'flex-r' AND variant = 'hard'"
        )
        conn.execute("INSERT INTO runs SELECT * FROM t")
    conn.close()


def test_section_7_2_on_both_suites(tmp_path: Path) -> None:
    db = make_db(tmp_path / "both.sqlite", campaigns=("competence",))
    page = _page(tmp_path, db)
    assert "--suite tight" in page and "<table class='suites'>" not in page  # only the slack suite: say how
    add_tight_suite(db)
    page = _page(tmp_path, db)
    suites = page[page.index("<h3 id='suites'>") : page.index("<h2 id='scaling'>")]
    assert "slack bounds" in suites and "generators' tight bounds" in suites
    hard = re.search(r"<tr><td>Planetary Rover \(Hard\)</td>(.*?)</tr>", suites)
    assert hard is not None
    cells = re.findall(r"<td>([^<]*)(?:<small>\((\d+)/(\d+)\)</small>)?</td>", hard.group(1))
    # slack FLEX-R repaired 3 of 4 (one failure in the fixture), tight FLEX-R none
    assert cells[1][1:] == ("3", "4") and cells[4][1:] == ("0", "4")
    assert "<a href='#suites'>competence-tight</a>" in page
