"""FLEX-RR end to end: the thesis' worked examples, stability, determinism and conservative safety."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import run_cli, run_json
from flexrr import domains
from flexrr.generate import generate
from flexrr.lang.load import domain_from_text, load_domain, problem_from_text
from flexrr.lang.planfile import parse_plan_text
from flexrr.simulate.apply import goal_violation
from flexrr.simulate.predict import Status, predict
from flexrr.supervise.environment import ReplayEnvironment, SimulatedEnvironment, bind_observation
from flexrr.supervise.log import EventLog, without_timings
from flexrr.supervise.loop import Config, Supervisor
from flexrr.supervise.noise import parse_noise
from flexrr.supervise.stability import Costs, distance, stability
from flexrr.task.ground import ground
from flexrr.task.plan import Step, bind_plan
from flexrr.task.stateio import Observation


def _log(path: Path) -> list[dict]:  # type: ignore[type-arg]
    return [json.loads(line) for line in path.read_text().splitlines()]


def _repairs(events: list[dict]) -> list[dict]:  # type: ignore[type-arg]
    return [r for e in events if e["event"] == "step" for r in e.get("repairs", [])]


# ------------------------------------------------------------------ §6.7 worked examples
# The thesis' FLEX-RR is purely reactive: ``--reserve 0`` (the default keeps a reserve, tested below).

THESIS = ("--reserve", "0")


def test_rover_scenario_1_reconfigures(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    code, doc = run_json(
        "run", "rover", "fig6-2", "fig6-2", "--events", "scenario1", *THESIS, "--log", str(log)
    )
    assert code == 0 and doc["outcome"] == "success"
    assert doc["reconfigurations"] == 1 and doc["replans"] == 0
    (repair,) = _repairs(_log(log))
    assert repair["kind"] == "reconfigure" and repair["changed"] == 1
    assert "(comm r1 c) @ch2" in repair["plan"]  # the only one-change repair (see domains/README.md)
    assert doc["final_state"]["fluents"]["(power r1)"] > 300


def test_rover_scenario_2_replans_with_a_communication(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    code, doc = run_json(
        "run", "rover", "fig6-2", "fig6-2", "--events", "scenario2", *THESIS, "--log", str(log)
    )
    assert code == 0 and doc["outcome"] == "success"
    assert doc["replans"] == 1
    recon, replan = _repairs(_log(log))
    assert recon["kind"] == "reconfigure" and recon["answer"] == "infeasible"
    assert replan["kind"] == "replan"
    new_steps = replan["plan"].splitlines()[2:]
    assert sum(s.startswith("(comm") for s in new_steps) == 2  # a comm is added (Fig. 6.6)


def test_zenotravel_fig_6_8_reconfigures_like_the_thesis(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    code, doc = run_json(
        "run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-8", *THESIS, "--log", str(log)
    )
    assert code == 0 and doc["reconfigurations"] == 1 and doc["replans"] == 0
    (repair,) = _repairs(_log(log))
    plan = repair["plan"].splitlines()
    assert plan[5] == "(fly f1 a2 a3) @cruise"  # zoom → cruise
    assert repair["changed"] == 3  # and two steps made express (Fig. 6.8)
    assert sum("@express" in s for s in plan[3:]) == 2


def test_the_default_reserve_keeps_more_room_on_scenario_1(tmp_path: Path) -> None:
    reactive, default = tmp_path / "reactive.jsonl", tmp_path / "default.jsonl"
    _, thesis = run_json(
        "run", "rover", "fig6-2", "fig6-2", "--events", "scenario1", *THESIS, "--log", str(reactive)
    )
    code, doc = run_json("run", "rover", "fig6-2", "fig6-2", "--events", "scenario1", "--log", str(default))
    assert code == 0 and doc["outcome"] == "success"
    events = _log(default)
    proactive = [e["reserve"] for e in events if e["event"] == "step" and "reserve" in e]
    assert proactive and all(r["proactive"] for r in proactive)
    adopted = [r for r in proactive if r["answer"] == "reconfigured"]
    assert adopted and doc["reconfigurations"] == 1 + len(adopted)  # the impasse's, then the reserve's
    room = {
        name: d["final_state"]["fluents"]["(power r1)"] - 300
        for name, d in (("thesis", thesis), ("default", doc))
    }
    assert room["default"] > room["thesis"] > 0


def test_zenotravel_fig_6_9_replans_with_a_refuel(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    code, doc = run_json(
        "run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-9", *THESIS, "--log", str(log)
    )
    assert code == 0 and doc["replans"] == 1 and doc["reconfigurations"] == 0
    recon, replan = _repairs(_log(log))
    # the root bound proves the fuel goal out of reach; the conflict names what fails first: step 5's fuel
    assert recon["answer"] == "infeasible" and set(recon["conflict"]) == {
        "step 5 @cruise: (>= (fuel f1) (* (distance a2 a3) (cruise-burn f1)))",
        "step 5 @zoom: (>= (fuel f1) (* (distance a2 a3) (zoom-burn f1)))",
    }
    assert "(refuel f1 a2)" in replan["plan"]


@pytest.mark.parametrize("config,outcome", [("flex-r", "failure"), ("flex-replan", "success")])
def test_configurations_on_fig_6_9(config: str, outcome: str) -> None:
    code, doc = run_json("run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-9", "--config", config)
    assert doc["outcome"] == outcome and code == (0 if outcome == "success" else 1)
    if config == "flex-replan":
        assert doc["reconfigurations"] == 0 and doc["replans"] == 1


def test_demo_shows_both_repair_kinds(tmp_path: Path) -> None:
    code, out, err = run_cli("demo", "--out", str(tmp_path))
    assert code == 0, err
    assert "ReCon reconfigures" in out and "Replan" in out and "goal reached" in out
    events = _log(tmp_path / "run.jsonl")
    kinds = {r["kind"] for r in _repairs(events) if "plan" in r}
    assert kinds == {"reconfigure", "replan"}
    assert (tmp_path / "report.html").read_text().startswith("<!doctype html>")


def test_run_without_a_plan_plans_first() -> None:
    code, doc = run_json("run", "zenotravel", "fig6-7")
    assert code == 0 and doc["outcome"] == "success" and doc["steps"] > 0


def test_events_errors_are_located(tmp_path: Path) -> None:
    bad = tmp_path / "bad.events.json"
    bad.write_text('[{"after_step": 1,\n  "set": {"(fuel f9)": 3}}]')
    code, _, err = run_cli("run", "zenotravel", "fig6-7", "fig6-7", "--events", str(bad))
    assert code == 2 and err.startswith(f"{bad}:2:11: ") and "unknown object 'f9'" in err
    code, _, err = run_cli("run", "zenotravel", "fig6-7", "fig6-7", "--noise", "fuel:gauss")
    assert code == 2 and "--noise" in err
    code, _, err = run_cli("run", "zenotravel", "fig6-7", "fig6-7", "--reserve", "-1")
    assert code == 2 and "--reserve must be between 0 and 10" in err
    code, _, err = run_cli(
        "reconfigure", "zenotravel", "fig6-7", "fig6-7", "--state", "fig6-8", "--step", "3", "--reserve", "11"
    )
    assert code == 2 and "--reserve must be between 0 and 10" in err


# ------------------------------------------------------------------ stability (§4.5.1)

ORIGINAL = [
    ("debark p2", "normal"),
    ("board p3", "normal"),
    ("fly a2 a3", "zoom"),
    ("debark p1", "normal"),
    ("debark p3", "normal"),
]
RECONFIGURED = [
    ("debark p2", "normal"),
    ("board p3", "normal"),
    ("fly a2 a3", "cruise"),
    ("debark p1", "express"),
    ("debark p3", "express"),
]
REPLANNED = [
    ("debark p2", "express"),
    ("board p3", "express"),
    ("refuel", "default"),
    ("fly a2 a3", "zoom"),
    ("debark p1", "express"),
    ("debark p3", "express"),
]


def test_stability_examples_of_figures_4_5_and_4_6() -> None:
    assert distance(RECONFIGURED, ORIGINAL) == 3 and stability(RECONFIGURED, ORIGINAL) == pytest.approx(0.94)
    assert distance(REPLANNED, ORIGINAL) == 9
    assert stability(REPLANNED, ORIGINAL) == pytest.approx(46 / 55)  # 0.836
    assert distance([("a", "m")], [("b", "m")]) == 10  # no substitution of actions: delete + insert
    assert distance([("a", "m"), ("b", "m")], [("b", "m"), ("a", "m")]) == 6  # one swap


def test_cli_stability(tmp_path: Path) -> None:
    a, b = tmp_path / "a.plan", tmp_path / "b.plan"
    a.write_text("(fly f1 a b) @zoom\n(debark p1 f1 b) @normal\n")
    b.write_text("(fly f1 a b) @cruise\n(debark p1 f1 b) @normal\n")
    code, out, _ = run_cli("stability", str(a), str(b), "--json")
    assert code == 0 and json.loads(out) == {"distance": 1.0, "trivial": 20.0, "stability": 0.95}


plans = st.lists(st.tuples(st.sampled_from("abcd"), st.sampled_from(["x", "y"])), max_size=6)


@settings(max_examples=300, deadline=None)
@given(
    a=plans,
    b=plans,
    c=plans,
    alpha=st.floats(1, 10),
    ratio=st.floats(1, 2),
    gamma=st.one_of(st.just(0.0), st.floats(0.01, 3)),
)  # a γ of 1e-300 would round stability to 1
def test_distance_is_a_metric_and_stability_is_in_0_1(a, b, c, alpha, ratio, gamma) -> None:  # type: ignore[no-untyped-def]
    costs = Costs(alpha, gamma, alpha * ratio)  # α ≤ θ ≤ 2α
    assert distance(a, b, costs) == pytest.approx(distance(b, a, costs))
    assert distance(a, c, costs) <= distance(a, b, costs) + distance(b, c, costs) + 1e-9
    s = stability(a, b, costs)
    assert 0.0 <= s <= 1.0
    assert (s == 1.0) == (a == b or (gamma == 0 and [x for x, _ in a] == [x for x, _ in b]))


# ------------------------------------------------------------------ determinism and safety


def test_same_seed_same_log(tmp_path: Path) -> None:
    logs = []
    for k in range(2):
        path = tmp_path / f"run{k}.jsonl"
        run_cli(
            "run",
            "rover",
            "fig6-2",
            "fig6-2",
            "--events",
            "demo",
            "--noise",
            "power:gauss:0.02,time:uniform:0.05",
            "--seed",
            "7",
            "--log",
            str(path),
            "--json",
        )
        logs.append([without_timings(e) for e in _log(path)])
    assert logs[0] == logs[1]
    other = tmp_path / "other.jsonl"
    run_cli(
        "run",
        "rover",
        "fig6-2",
        "fig6-2",
        "--noise",
        "power:gauss:0.02",
        "--seed",
        "8",
        "--log",
        str(other),
        "--json",
    )
    assert [without_timings(e) for e in _log(other)] != logs[0]


def test_replaying_a_log_gives_the_same_run(tmp_path: Path) -> None:
    path = tmp_path / "run.jsonl"
    run_json("run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-8", "--log", str(path))
    dp = domains.resolve_domain("zenotravel")
    task, _ = _task_from(dp, "fig6-7")
    plan = bind_plan(task, parse_plan_text((Path(dp).parent / "fig6-7.plan").read_text()))
    summary = Supervisor(task, plan, ReplayEnvironment.from_log(path)).run()
    recorded = _log(path)[-1]
    assert summary.outcome == recorded["outcome"] and list(summary.executed) == recorded["executed"]


def _task_from(domain_path: str, problem: str):  # type: ignore[no-untyped-def]
    from flexrr.lang.load import load_problem

    domain = load_domain(domain_path)
    return ground(domain, load_problem(domains.resolve_in(domain_path, problem, "problem"), domain)), domain


class _Watched(SimulatedEnvironment):
    """A simulator that checks, whenever it is asked to act, that the supervisor's plan is predicted valid."""

    supervisor: Supervisor

    def execute(self, step: Step) -> None:
        sup = self.supervisor
        task, state = bind_observation(sup.task, self.world)
        executed = self.executed
        assert sup.plan[executed] is step
        assert predict(task, sup.plan, state, executed).status is Status.VALID
        super().execute(step)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    domain=st.sampled_from(["rover", "zenotravel", "driverlog"]),
    size=st.integers(4, 7),
    seed=st.integers(0, 10**6),
    level=st.floats(0.02, 0.3),
    mode=st.sampled_from(["flex-rr", "flex-r", "flex-replan"]),
)
def test_never_executes_an_invalid_plan_and_succeeds_only_at_the_goal(
    domain: str, size: int, seed: int, level: float, mode: str
) -> None:
    generated = generate(domain, size, seed, tightness=0.0)  # nominally valid, noise makes it deviate
    dom = load_domain(domains.resolve_domain(domain))
    task = ground(dom, problem_from_text(generated.problem_text, dom, "generated.pddl"))
    plan = bind_plan(task, parse_plan_text(generated.plan_text))
    noise = parse_noise(
        ",".join(
            f"{f}:gauss+:{level:.3f}"
            for f in ("power", "time", "fuel", "fuel-used", "time-spent", "total-fuel-used")
        )
    )
    env = _Watched(task, noise, seed=seed)
    # small budgets: the property is about safety, whatever the repairs find in time
    sup = Supervisor(task, plan, env, Config(mode=mode, recon_budget_s=2, replan_budget_s=3), EventLog())
    env.supervisor = sup
    summary = sup.run()
    if summary.outcome == "success":
        final_task, final_state = bind_observation(sup.task, env.observe())
        assert goal_violation(final_task, final_state) is None


def test_observation_changing_a_static_fact_is_followed(tmp_path: Path) -> None:
    # a road disappears (a static atom): the model is re-grounded and the planner finds a way around
    events = tmp_path / "road.events.json"
    events.write_text(
        '[{"after_step": 1, "delete": ["(road b c)"], "add": ["(road b d)", "(road d c)"],'
        ' "set": {"(distance b d) ": 10, "(distance d c)": 10}}]'
    )
    code, doc = run_json("run", "rover", "fig6-2", "fig6-2", "--events", str(events))
    assert doc["replans"] >= 1, doc
    assert code == 0 and doc["outcome"] == "success"


__all__ = ["Observation", "domain_from_text"]


@pytest.mark.parametrize("events", ["fig6-8", "fig6-9"])
def test_kernel_monitoring_takes_the_same_decisions(events: str) -> None:
    _, plain = run_json("run", "zenotravel", "fig6-7", "fig6-7", "--events", events)
    _, kernel = run_json("run", "zenotravel", "fig6-7", "fig6-7", "--events", events, "--kernel-monitoring")
    assert without_timings(plain) == without_timings(kernel)


def test_kernel_replanning_patches_the_plan() -> None:
    code, doc = run_json("run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-9", "--kernel-replanning")
    assert code == 0 and doc["outcome"] == "success"
    assert doc["kernel_replans"] + doc["replans"] == 1
