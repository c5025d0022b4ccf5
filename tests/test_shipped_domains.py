"""The shipped domains (App. C) and the thesis' scenarios (§4.3, §6.7), checked by simulation.

Every claim made in ``src/flexrr/domains/README.md`` is checked here: the
nominal plans are valid, each scenario has the status the thesis gives it, a
valid modality reassignment exists (or provably does not, by brute force over
every assignment of the remaining steps), and the replans are valid.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import pytest

from flexrr import domains
from flexrr.cli.main import main
from flexrr.lang.load import load_domain, load_problem
from flexrr.lang.planfile import read_plan_file
from flexrr.simulate.apply import applicable_modalities
from flexrr.simulate.predict import Prediction, Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, bind_plan, with_modality
from flexrr.task.stateio import problem_from_observation, read_observation, state_from_observation
from flexrr.task.task import State, Task


@dataclass(frozen=True)
class Case:
    task: Task
    plan: Plan
    state: State
    start: int

    def predict(self, plan: Plan | None = None) -> Prediction:
        return predict(self.task, self.plan if plan is None else plan, self.state, self.start)

    def value(self, prediction: Prediction, fluent: str) -> float:
        v = self.task.value(prediction.final_state, fluent)
        assert v is not None, fluent
        return v

    def assign(self, modalities: Sequence[str]) -> Plan:
        """The plan with the remaining steps in ``modalities`` (one name per remaining step)."""
        rest = self.plan[self.start :]
        assert len(modalities) == len(rest)
        return self.plan[: self.start] + tuple(
            with_modality(s, m) for s, m in zip(rest, modalities, strict=True)
        )

    def assignments(self) -> Iterator[tuple[tuple[str, ...], int, Prediction]]:
        """Every modality assignment of the remaining steps: names, number of changes, prediction."""
        rest = self.plan[self.start :]
        choices = [[m.name for m in s.action.modalities] for s in rest]
        for combo in itertools.product(*choices):
            changes = sum(1 for s, m in zip(rest, combo, strict=True) if s.modality.name != m)
            yield combo, changes, self.predict(self.assign(combo))

    def valid_assignments(self) -> list[tuple[tuple[str, ...], int]]:
        return [(c, n) for c, n, p in self.assignments() if p.status is Status.VALID]


def folder(name: str) -> Path:
    return domains.root() / name


def load_case(
    name: str, problem: str, plan: str, state: str | None = None, start: int = 0, regrounding: bool = False
) -> Case:
    f = folder(name)
    domain = load_domain(f / "domain.pddl")
    prob = load_problem(f / f"{problem}.pddl", domain)
    task = ground(domain, prob)
    init = task.init
    if state is not None:
        obs = read_observation(f / f"{state}.json", domain, prob)
        bound = state_from_observation(task, obs)
        if bound is None:
            assert regrounding, f"{state}.json changes static facts of {problem}.pddl"
            task = ground(domain, problem_from_observation(prob, obs))
            bound = task.init
        init = bound
    steps = bind_plan(task, read_plan_file(f / f"{plan}.plan"))
    return Case(task, steps, init, start)


def modalities(case: Case) -> tuple[str, ...]:
    return tuple(s.modality.name for s in case.plan[case.start :])


# ---------------------------------------------------------------- what is shipped


def test_three_domains_are_shipped_with_their_files() -> None:
    assert domains.shipped() == ["driverlog", "rover", "rover-acts", "zenotravel"]  # rover-acts: Ch. 9
    names = {d: sorted(p.name for p in domains.files(d)) for d in domains.shipped()}
    assert names["rover"] == [
        "demo.events.json",
        "fig6-2.pddl",
        "fig6-2.plan",
        "scenario1.events.json",
        "scenario1.json",
        "scenario2-replan.plan",
        "scenario2.events.json",
        "scenario2.json",
    ]
    assert names["zenotravel"] == [
        "fig6-7.pddl",
        "fig6-7.plan",
        "fig6-8.events.json",
        "fig6-8.json",
        "fig6-9-replan.plan",
        "fig6-9.events.json",
        "fig6-9.json",
    ]
    assert names["driverlog"] == ["example-delay.json", "example.pddl", "example.plan"]
    assert (domains.root() / "README.md").is_file()


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        (
            "rover",
            {"drive": ["safe", "cruise", "agile"], "tp": ["lr", "hr"], "comm": ["ch1", "ch2"]},
        ),
        (
            "zenotravel",
            {
                "board": ["normal", "express"],
                "debark": ["normal", "express"],
                "fly": ["cruise", "zoom"],
                "refuel": ["default"],
            },
        ),
        (
            "driverlog",
            {
                "loadtruck": ["safe", "normal"],
                "unloadtruck": ["default"],
                "boardtruck": ["default"],
                "disembarktruck": ["default"],
                "drivetruck": ["normal", "fast"],
                "walk": ["default"],
            },
        ),
    ],
)
def test_actions_and_modalities(name: str, expected: dict[str, list[str]]) -> None:
    domain = load_domain(folder(name) / "domain.pddl")
    got = {a.name: [m.name for m in a.modalities] for a in domain.actions}
    assert got == expected


@pytest.mark.parametrize(
    ("name", "problem", "state"),
    [
        ("rover", "fig6-2", "scenario1"),
        ("rover", "fig6-2", "scenario2"),
        ("zenotravel", "fig6-7", "fig6-8"),
        ("zenotravel", "fig6-7", "fig6-9"),
        ("driverlog", "example", "example-delay"),
    ],
)
def test_state_files_are_full_states_with_the_problems_static_facts(
    name: str, problem: str, state: str
) -> None:
    f = folder(name)
    domain = load_domain(f / "domain.pddl")
    prob = load_problem(f / f"{problem}.pddl", domain)
    task = ground(domain, prob)
    obs = read_observation(f / f"{state}.json", domain, prob)
    assert obs.atoms >= task.static_atoms
    assert all(obs.fluents.get(k) == v for k, v in task.static_values.items())
    assert set(obs.fluents) >= set(task.fluents)
    assert all(v is not None for v in obs.fluents.values())
    assert state_from_observation(task, obs) is not None


# ---------------------------------------------------------------- rover


def test_rover_comm_frees_the_memory_under_pddl21_semantics() -> None:
    case = load_case("rover", "fig6-2", "fig6-2")
    trace = predict(case.task, case.plan, trace=True).trace
    assert trace is not None
    before, after = trace[-2], trace[-1]
    assert case.task.value(before, "(memory r1)") == 0
    assert case.task.value(before, "(memoryc r1)") == 4
    assert case.task.value(after, "(memory r1)") == 4
    assert case.task.value(after, "(memoryc r1)") == 0
    # the duration of comm reads the stored data before it is freed: 4 units / bandwidth 1
    t_before, t_after = case.task.value(before, "(time)"), case.task.value(after, "(time)")
    assert t_before is not None and t_after == pytest.approx(t_before + 4)


def test_rover_nominal_plan_is_valid_close_to_fig_4_2() -> None:
    case = load_case("rover", "fig6-2", "fig6-2")
    assert modalities(case) == ("cruise", "hr", "cruise", "hr", "ch1")
    p = case.predict()
    assert p.status is Status.VALID
    assert case.value(p, "(power r1)") == pytest.approx(334)
    assert case.value(p, "(time)") == pytest.approx(46)
    assert case.value(p, "(memory r1)") == pytest.approx(4)


def test_rover_scenario1_partially_valid_by_power() -> None:
    case = load_case("rover", "fig6-2", "fig6-2", "scenario1", 1)
    p = case.predict()
    assert p.status is Status.PARTIALLY_VALID
    assert p.failure is not None and p.failure.step is None
    assert "power" in p.failure.condition
    assert case.value(p, "(power r1)") == pytest.approx(290)
    assert case.value(p, "(time)") == pytest.approx(46)


def test_rover_scenario1_can_be_reconfigured() -> None:
    case = load_case("rover", "fig6-2", "fig6-2", "scenario1", 1)
    valid = case.valid_assignments()
    assert len(valid) == 5
    assert min(n for _, n in valid) == 1
    assert [c for c, n in valid if n == 1] == [("hr", "cruise", "hr", "ch2")]
    p = case.predict(case.assign(("hr", "cruise", "hr", "ch2")))
    assert p.status is Status.VALID
    assert case.value(p, "(power r1)") == pytest.approx(302)
    assert case.value(p, "(time)") == pytest.approx(44)


def test_rover_scenario1_safe_drive_restores_power_but_not_time() -> None:
    case = load_case("rover", "fig6-2", "fig6-2", "scenario1", 1)
    p = case.predict(case.assign(("hr", "safe", "hr", "ch1")))
    assert p.status is Status.PARTIALLY_VALID
    assert case.value(p, "(power r1)") > 300
    assert case.value(p, "(time)") >= 50
    assert p.failure is not None and "time" in p.failure.condition
    assert not any(c[1] == "safe" for c, _ in case.valid_assignments())


def test_rover_scenario2_no_reconfiguration() -> None:
    case = load_case("rover", "fig6-2", "fig6-2", "scenario2", 2)
    assert case.task.value(case.state, "(memory r1)") == 0
    p = case.predict()
    assert p.status is Status.PARTIALLY_VALID
    assert p.failure is not None and p.failure.step == 3
    assert p.failure.kind == "numeric" and "memory" in p.failure.condition
    assert sum(1 for _ in case.assignments()) == 12
    assert case.valid_assignments() == []
    # tp c is inapplicable in every modality, whatever the drive before it does
    for combo, _, pred in case.assignments():
        assert pred.failure is not None and pred.failure.step == 3, combo
    after_drive = predict(case.task, case.plan[:3], case.state, 2, trace=True).final_state
    assert applicable_modalities(case.task, after_drive, case.plan[3].action) == ()


def test_rover_scenario2_replan_is_valid() -> None:
    case = load_case("rover", "fig6-2", "scenario2-replan", "scenario2", 0)
    assert case.plan[0].action.name == "(comm r1 b)"
    p = case.predict()
    assert p.status is Status.VALID
    assert case.value(p, "(power r1)") == pytest.approx(321)
    assert case.value(p, "(time)") == pytest.approx(48)
    assert case.value(p, "(memory r1)") == pytest.approx(4)
    # without the first communication the same tail fails
    tail = load_case("rover", "fig6-2", "scenario2-replan", "scenario2", 1)
    assert tail.predict().status is Status.PARTIALLY_VALID


# ---------------------------------------------------------------- zenotravel


def test_zeno_nominal_plan_is_valid() -> None:
    case = load_case("zenotravel", "fig6-7", "fig6-7")
    assert modalities(case) == ("normal", "normal", "cruise", "normal", "normal", "zoom", "normal", "normal")
    p = case.predict()
    assert p.status is Status.VALID
    assert case.value(p, "(fuel f1)") == pytest.approx(500)
    assert case.value(p, "(total-fuel-used)") == pytest.approx(7500)
    assert case.value(p, "(time-spent)") == pytest.approx(17440)


FIG_6_8 = ("normal", "normal", "cruise", "express", "express")


def test_zeno_fig6_8_partially_valid() -> None:
    case = load_case("zenotravel", "fig6-7", "fig6-7", "fig6-8", 3)
    nominal = load_case("zenotravel", "fig6-7", "fig6-7")
    after_fly = predict(nominal.task, nominal.plan[:3]).final_state
    for fluent in ("(total-fuel-used)", "(time-spent)"):
        observed, predicted = case.task.value(case.state, fluent), nominal.task.value(after_fly, fluent)
        assert observed is not None and predicted is not None and observed > predicted
    assert case.task.value(case.state, "(fuel f1)") == pytest.approx(3400)
    p = case.predict()
    assert p.status is Status.PARTIALLY_VALID
    assert p.failure is not None and p.failure.step == 5 and p.failure.kind == "numeric"


def test_zeno_fig6_8_minimal_reconfiguration_is_fig_6_8() -> None:
    case = load_case("zenotravel", "fig6-7", "fig6-7", "fig6-8", 3)
    valid = case.valid_assignments()
    assert valid
    assert min(n for _, n in valid) == 3
    assert all(c[2] == "cruise" for c, _ in valid)
    assert (FIG_6_8, 3) in valid
    p = case.predict(case.assign(FIG_6_8))
    assert p.status is Status.VALID
    assert case.value(p, "(time-spent)") == pytest.approx(20920)
    assert case.value(p, "(fuel f1)") == pytest.approx(1400)
    # one express step is not enough
    one = case.predict(case.assign(("normal", "normal", "cruise", "normal", "express")))
    assert one.status is Status.PARTIALLY_VALID
    assert case.value(one, "(time-spent)") >= 21000


def test_zeno_fig6_9_no_reconfiguration() -> None:
    case = load_case("zenotravel", "fig6-7", "fig6-7", "fig6-9", 3)
    assert case.task.value(case.state, "(fuel f1)") == pytest.approx(1800)
    p = case.predict()
    assert p.status is Status.PARTIALLY_VALID
    assert sum(1 for _ in case.assignments()) == 32
    assert case.valid_assignments() == []


def test_zeno_fig6_9_replan_is_valid() -> None:
    case = load_case("zenotravel", "fig6-7", "fig6-9-replan", "fig6-9", 0)
    assert [s.action.name for s in case.plan] == [
        "(debark p2 f1 a2)",
        "(board p3 f1 a2)",
        "(refuel f1 a2)",
        "(fly f1 a2 a3)",
        "(debark p1 f1 a3)",
        "(debark p3 f1 a3)",
    ]
    assert modalities(case) == ("express", "express", "default", "zoom", "express", "express")
    p = case.predict()
    assert p.status is Status.VALID
    assert case.value(p, "(fuel f1)") == pytest.approx(6500)
    assert case.value(p, "(total-fuel-used)") == pytest.approx(9700)
    assert case.value(p, "(time-spent)") == pytest.approx(19580)
    # the zoom is needed even after refuelling: a cruise misses the time goal
    cruise = case.predict(case.assign(("express", "express", "default", "cruise", "express", "express")))
    assert cruise.status is Status.PARTIALLY_VALID


# ---------------------------------------------------------------- driverlog


def test_driverlog_example_is_valid_and_modalities_matter() -> None:
    case = load_case("driverlog", "example", "example")
    assert 10 <= len(case.plan) <= 15
    p = case.predict()
    assert p.status is Status.VALID
    assert case.value(p, "(time-spent)") == pytest.approx(67)
    assert case.value(p, "(fuel-used)") == pytest.approx(132)
    drives = [i for i, s in enumerate(case.plan) if s.action.schema == "drivetruck"]
    assert len(drives) == 3

    def drives_in(mod: str) -> Plan:
        return tuple(with_modality(s, mod) if i in drives else s for i, s in enumerate(case.plan))

    slow = case.predict(drives_in("normal"))
    assert slow.status is Status.PARTIALLY_VALID and case.value(slow, "(time-spent)") >= 70
    fast = case.predict(drives_in("fast"))
    assert fast.status is Status.PARTIALLY_VALID and case.value(fast, "(fuel-used)") >= 160


def test_driverlog_fuel_rates_follow_the_load() -> None:
    case = load_case("driverlog", "example", "example")
    trace = predict(case.task, case.plan, trace=True).trace
    assert trace is not None
    rate = [case.task.value(s, "(fuel-per-minute-normal t1)") for s in trace]
    load = [case.task.value(s, "(load t1)") for s in trace]
    # loads at steps 2 and 6, unloads at steps 10 and 11: +1, +2, -2, -1
    assert rate[0] == 2 and rate[3] == 3 and rate[7] == 5 and rate[11] == 3 and rate[12] == 2
    assert load[7] == 2 and load[12] == 0
    # normal loading needs load < capacity/2 = 2: with the load at 2 only safe loading is possible
    before_second_load = trace[6]
    load2 = State(
        before_second_load.atoms,
        tuple(
            2.0 if name == "(load t1)" else v
            for name, v in zip(case.task.fluents, before_second_load.values, strict=True)
        ),
    )
    action = case.plan[6].action
    assert action.name == "(loadtruck o2 t1 s1)"
    assert [m.name for m in applicable_modalities(case.task, before_second_load, action)] == [
        "safe",
        "normal",
    ]
    assert [m.name for m in applicable_modalities(case.task, load2, action)] == ["safe"]


def test_driverlog_delay_repaired_by_driving_back_fast() -> None:
    case = load_case("driverlog", "example", "example", "example-delay", 6)
    p = case.predict()
    assert p.status is Status.PARTIALLY_VALID
    assert case.value(p, "(time-spent)") == pytest.approx(71)
    valid = case.valid_assignments()
    assert min(n for _, n in valid) == 1
    one = [c for c, n in valid if n == 1]
    assert len(one) == 1 and one[0][-2] == "fast"
    fixed = case.predict(case.assign(one[0]))
    assert case.value(fixed, "(time-spent)") == pytest.approx(65)
    assert case.value(fixed, "(fuel-used)") == pytest.approx(156)


# ---------------------------------------------------------------- command line


@pytest.mark.parametrize(
    ("argv", "code", "status"),
    [
        (["rover", "fig6-2", "fig6-2"], 0, "valid"),
        (["rover", "fig6-2", "fig6-2", "--state", "scenario1", "--from-step", "1"], 1, "partially-valid"),
        (["rover", "fig6-2", "fig6-2", "--state", "scenario2", "--from-step", "2"], 1, "partially-valid"),
        (["rover", "fig6-2", "scenario2-replan", "--state", "scenario2", "--from-step", "0"], 0, "valid"),
        (["zenotravel", "fig6-7", "fig6-7"], 0, "valid"),
        (["zenotravel", "fig6-7", "fig6-7", "--state", "fig6-8", "--from-step", "3"], 1, "partially-valid"),
        (["zenotravel", "fig6-7", "fig6-7", "--state", "fig6-9", "--from-step", "3"], 1, "partially-valid"),
        (["zenotravel", "fig6-7", "fig6-9-replan", "--state", "fig6-9"], 0, "valid"),
        (["driverlog", "example", "example"], 0, "valid"),
        (
            ["driverlog", "example", "example", "--state", "example-delay", "--from-step", "6"],
            1,
            "partially-valid",
        ),
    ],
)
def test_cli_validate_shipped(
    argv: list[str], code: int, status: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["validate", *argv, "--json"]) == code
    doc = json.loads(capsys.readouterr().out)
    assert doc["status"] == status
    assert main(["validate", *argv]) == code


def test_cli_validate_scenario1_trace_json(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["validate", "rover", "fig6-2", "fig6-2", "--state", "scenario1", "--from-step", "1"]
    assert main([*argv, "--json", "--trace"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["trace"]) == 5
    assert doc["trace"][0]["fluents"]["(power r1)"] == 764
    assert doc["final_state"]["fluents"]["(power r1)"] == pytest.approx(290)


@pytest.mark.parametrize("name", ["rover", "zenotravel", "driverlog"])
def test_cli_flatten_and_domains(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["flatten", name]) == 0
    flat = capsys.readouterr().out
    domain = load_domain(folder(name) / "domain.pddl")
    for action in domain.actions:
        for m in action.modalities:
            flat_name = action.name if len(action.modalities) == 1 else f"{action.name}_{m.name}"
            assert f"(:action {flat_name}\n" in flat
    assert main(["domains", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert sorted(listing) == ["driverlog", "rover", "rover-acts", "zenotravel"]
    assert len(listing[name]["files"]) == len(domains.files(name))
