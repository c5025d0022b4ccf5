"""The run report (flexrr.report): built from the event log alone, its plotted values equal the log's."""

from __future__ import annotations

import html
import json
import math
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import run_cli, run_json
from flexrr.report import run_report
from flexrr.report.numbers import against, number
from flexrr.report.runlog import parse, read_events

DATA = Path(__file__).parent / "data"

# ------------------------------------------------------------------ numbers


def test_a_shortfall_is_never_rounded_away() -> None:
    value, bound = against(1156.2, 1156.36)
    assert (value, bound) == ("1156.2", "1156.4")
    value, bound = against(300.0000004, 300.0)
    assert float(value) > float(bound)
    assert against(4.0, 4.0) == ("4", "4")
    assert against(1156.36, 1000.0) == ("1156", "1000")  # far apart: four figures are enough


@given(
    st.floats(min_value=-1e6, max_value=1e6, allow_nan=False),
    st.floats(min_value=-1e6, max_value=1e6, allow_nan=False),
)
def test_printed_pairs_compare_as_the_exact_pairs(a: float, b: float) -> None:
    pa, pb = against(a, b)
    exact = (a > b) - (a < b)
    printed = (float(pa) > float(pb)) - (float(pa) < float(pb))
    assert printed == exact or abs(a - b) < 1e-12 * max(1.0, abs(a))


def test_numbers_at_the_edge() -> None:
    assert number(None) == "–" and number(math.nan) == "nan" and number(-math.inf) == "-inf"
    assert number(0.36230145599) == "0.3623" and number(1156.36) == "1156" and number(-0.0) == "0"
    assert against(math.inf, 3.0) == ("inf", "3")


# ------------------------------------------------------------------ the page against the log


def page_data(page: str) -> dict[str, Any]:
    m = re.search(r"<script type='application/json' id='report-data'>(.*?)</script>", page, re.S)
    assert m, "no report-data block"
    return json.loads(m.group(1).replace("<\\/", "</"))  # type: ignore[no-any-return]


def drawn_observed(page: str) -> dict[str, list[tuple[float, float]]]:
    """The observed points each plot's SVG draws (its circles' data attributes), by fluent."""
    out = {}
    for svg in re.findall(r"<svg class='plot'.*?</svg>", page, re.S):
        fluent = html.unescape(re.search(r"data-fluent='([^']*)'", svg).group(1))  # type: ignore[union-attr]
        group = re.search(r"<g class='series' data-label='observed[^']*'>(.*?)</g>", svg, re.S)
        assert group, f"no observed series for {fluent}"
        points = re.findall(r"data-x='([^']*)' data-y='([^']*)'", group.group(1))
        out[fluent] = [(float(x), float(y)) for x, y in points]
    return out


def check_against_log(events: list[dict[str, Any]], page: str) -> dict[str, Any]:
    """Every plotted value is the log's: observations, predictions, bounds, impasses."""
    data = page_data(page)
    first: dict[int, dict[str, Any]] = {}
    for e in events:
        if e["event"] == "step":
            first.setdefault(e["executed"], e)
    goal = {c["condition"]: -c["const"] for c in events[0].get("goal", []) if len(c.get("terms", {})) == 1}
    drawn = drawn_observed(page)
    assert set(drawn) == {p["fluent"] for p in data["fluents"]}
    for plot in data["fluents"]:
        f = plot["fluent"]
        logged = [[i, first[i]["observed"]["fluents"].get(f)] for i in sorted(first)]
        assert plot["observed"] == logged
        assert drawn[f] == [(float(i), v) for i, v in logged if v is not None]
        for b in plot["bounds"]:
            assert b["value"] == goal[b["condition"]]
        logged_predictions = [
            (e["executed"], e["predicted"][f])
            for e in events
            if e["event"] == "step" and f in e.get("predicted", {})
        ] + [
            (e["executed"], r["predicted"][f])
            for e in events
            if e["event"] == "step"
            for r in ([e["reserve"]] if "reserve" in e else []) + e.get("repairs", [])
            if f in r.get("predicted", {})
        ]
        assert sorted((p["start"], p["values"]) for p in plot["predicted"]) == sorted(logged_predictions)
    impasse_steps = [
        e["executed"]
        for e in events
        if e["event"] == "step" and e["status"] in ("partially-valid", "invalid")
    ]
    assert set(impasse_steps) <= set(data["impasses"])
    return data


SECTION_6_7 = [
    ("rover", "fig6-2", "fig6-2", "scenario1"),
    ("rover", "fig6-2", "fig6-2", "scenario2"),
    ("zenotravel", "fig6-7", "fig6-7", "fig6-8"),
    ("zenotravel", "fig6-7", "fig6-7", "fig6-9"),
]


@pytest.mark.parametrize(("domain", "problem", "plan", "events"), SECTION_6_7)
def test_the_section_6_7_reports_plot_the_logs_values(
    tmp_path: Path, domain: str, problem: str, plan: str, events: str
) -> None:
    log, out = tmp_path / "run.jsonl", tmp_path / "report.html"
    code, _ = run_json("run", domain, problem, plan, "--events", events, "--reserve", "0", "--log", str(log))
    assert code == 0
    code, doc = run_json("report", str(log), "-o", str(out))
    assert code == 0 and doc["report"] == str(out)
    page = out.read_text()
    logged = read_events(log)
    data = check_against_log(logged, page)
    assert data["impasses"], "every §6.7 example has an impasse"
    for step in data["impasses"]:  # each impasse is marked on every plot at its step
        assert page.count(f"<g class='impasse' data-x='{float(step)!r}'>") == len(data["fluents"])
    goal_fluents = {c["terms"].popitem()[0] for c in logged[0]["goal"] if len(c["terms"]) == 1}
    assert goal_fluents <= {p["fluent"] for p in data["fluents"]}
    assert "http://" not in page.replace("http://www.w3.org/2000/svg", "") and "https://" not in page


def test_a_shipped_log_gives_its_values(tmp_path: Path) -> None:
    events = read_events(DATA / "demo-run.jsonl")
    page = run_report(events)
    data = check_against_log(events, page)
    by_fluent = {p["fluent"]: p for p in data["fluents"]}
    assert {"(power r1)", "(time)", "(memory r1)"} <= set(by_fluent)
    assert by_fluent["(power r1)"]["bounds"] == [{"condition": "(> (power r1) 300)", "value": 300.0}]
    assert data["impasses"] == [1, 2]
    assert "short by 6" in page  # the goal predicted at 294 against > 300
    assert "step 4 (comm r1 c): ch1 → ch2" in page  # the reconfiguration, in words
    assert by_fluent["(power r1)"]["reserve"], "the demo keeps a reserve: its band is drawn"


def test_the_run_and_demo_commands_write_the_report(tmp_path: Path) -> None:
    out = tmp_path / "r.html"
    code, _ = run_json("run", "rover", "fig6-2", "fig6-2", "--events", "scenario1", "--report", str(out))
    assert code == 0 and "(power r1) against (&gt; (power r1) 300)" in out.read_text()
    code, stdout, _ = run_cli("demo", "--out", str(tmp_path / "demo"))
    assert code == 0 and "report:" in stdout
    page = (tmp_path / "demo" / "report.html").read_text()
    check_against_log(read_events(tmp_path / "demo" / "run.jsonl"), page)


def test_an_older_log_still_gives_a_page() -> None:
    new_keys = (
        "goal",
        "tracked",
        "domain",
        "problem",
        "predicted",
        "preconditions",
        "reserve_room",
        "values",
    )

    def strip(doc: Any) -> Any:
        if isinstance(doc, dict):
            return {k: strip(v) for k, v in doc.items() if k not in new_keys}
        if isinstance(doc, list):
            return [strip(v) for v in doc]
        return doc

    events = [strip(e) for e in read_events(DATA / "demo-run.jsonl")]
    page = run_report(events)
    assert "records no numeric bounds" in page and "reconfigured 1 step(s)" in page
    assert page_data(page)["impasses"] == [1, 2]


def test_a_bad_log_is_an_input_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"event": "start", "plan": ""}\n{"event": "step", oops}\n')
    code, _, err = run_cli("report", str(bad), "-o", str(tmp_path / "x.html"))
    assert code == 2 and err.startswith(f"{bad}:2:") and "Traceback" not in err
    bad.write_text('{"event": "step"}\n')
    code, _, err = run_cli("report", str(bad))
    assert code == 2 and f"{bad}:1:1:" in err
    code, _, err = run_cli("report", str(tmp_path / "absent.jsonl"))
    assert code == 2 and "cannot read" in err


def test_acts_records_get_their_section() -> None:
    events = read_events(DATA / "demo-run.jsonl")
    acts = {
        "event": "acts",
        "step": 0,
        "action": "(drive r1 a b)",
        "limit": {"roll-derivative": 5.0, "pitch-derivative": 5.0},
        "samples": [
            {"t": t, "pitch": 0.1 * t, "roll": 0.0, "dpitch": d, "droll": -d / 2, "modality": m}
            for t, d, m in [
                (0.0, 1.0, "cruise"),
                (1.0, 4.0, "cruise"),
                (2.0, 6.5, "cruise"),
                (3.0, 2.0, "safe"),
            ]
        ],
        "chronicles": [{"t": 2.0, "name": "hazardous-terrain", "direction": "slow-down"}],
        "switches": [{"t": 2.5, "from": "cruise", "to": "safe"}],
        "outcome": "completed",
        "progress": 1.0,
    }
    page = run_report([*events[:-1], acts, events[-1]])
    section = page[page.index("Durative steps under ActS") :]
    assert "<svg class='plot acts-plot'" in section
    assert "data-label='roll-derivative limit +5'" in section and "data-y='-5.0'" in section
    assert "<g class='chronicle' data-x='2.0'>" in section and "<g class='switch' data-x='2.5'>" in section
    assert "hazardous-terrain → slow-down" in section and "modality cruise → safe" in section
    dpitch = re.search(r"data-label='pitch derivative'>(.*?)</g>", section, re.S)
    assert dpitch and [float(y) for y in re.findall(r"data-y='([^']*)'", dpitch.group(1))] == [
        1.0,
        4.0,
        6.5,
        2.0,
    ]
    assert page_data(page)["acts"][0]["samples"] == acts["samples"]
    assert parse([*events[:-1], {**acts, "event": None, "kind": "acts"}]).acts  # the other discriminator


def test_no_impasse_says_so() -> None:
    events = read_events(DATA / "demo-run.jsonl")
    start = events[0]
    steps = [
        {
            "event": "step",
            "executed": 0,
            "status": "valid",
            "observed": {"fluents": {"(power r1)": 1000.0}},
            "execute": "(drive r1 a b) @cruise",
            "failure": None,
        },
        {"event": "step", "executed": 1, "status": "goal", "observed": {"fluents": {"(power r1)": 800.0}}},
    ]
    page = run_report([start, *steps])
    assert "no impasse, no repair" in page and "(power r1) = 800 against &gt; 300: met, 500 to spare" in page


def test_logs_at_the_edge(tmp_path: Path) -> None:
    events = read_events(DATA / "demo-run.jsonl")
    page = run_report(events[:1])  # a run that wrote its start and nothing else
    assert "steps executed</th><td>0 " in page and "unknown (the log has no summary)" in page
    odd = {
        "event": "step",
        "executed": 0,
        "status": "valid",
        "observed": {"fluents": {"(power r1)": math.nan}},
    }
    data = page_data(run_report([events[0], odd, {**odd, "executed": 1, "status": "goal"}]))
    power = next(p for p in data["fluents"] if p["fluent"] == "(power r1)")
    assert power["observed"] == [[0, None], [1, None]]  # undefined, not plotted as a number
    bad = tmp_path / "bad.jsonl"
    lines = (DATA / "demo-run.jsonl").read_text().splitlines()
    lines.insert(2, "")
    lines[3] = json.dumps({**json.loads(lines[3]), "executed": "one"})
    bad.write_text("\n".join(lines) + "\n")
    code, _, err = run_cli("report", str(bad), "-o", str(tmp_path / "x.html"))
    assert code == 2 and err.startswith(f"{bad}:4:1: ") and "'executed' must be a whole number" in err


def test_a_replayed_log_gives_the_same_page(tmp_path: Path) -> None:
    """A log played back through the replay environment (as a real robot's would be) reports the same run."""
    import flexrr
    from flexrr.supervise.environment import ReplayEnvironment
    from flexrr.supervise.log import EventLog, without_timings
    from flexrr.supervise.loop import Config, supervise

    path = tmp_path / "run.jsonl"
    code, _ = run_json("run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-8", "--log", str(path))
    assert code == 0
    loaded = flexrr.load("zenotravel", "fig6-7", "fig6-7")
    replayed = EventLog()
    supervise(loaded.task, loaded.plan, ReplayEnvironment.from_log(path), Config(), replayed)
    recorded = [without_timings(e) for e in read_events(path)]
    assert run_report([without_timings(e) for e in replayed.events]) == run_report(recorded)
