"""ReCon: every backend agrees with brute force, returns valid plans (Theorem 1), and changes the fewest modalities."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from flexrr.recon.backends.auto import AutoBackend
from flexrr.recon.dmap import Dmap
from flexrr.recon.reconfigure import reconfigure
from flexrr.recon.result import Answer
from flexrr.simulate.predict import Status, predict
from flexrr.task import expr as x
from flexrr.task.plan import Plan
from flexrr.task.task import State, Task
from recon_cases import brute_force, chain_case, compacted_zeno, generated_case, state_before, zeno_problems
from toy import PROBLEM, toy_plan, toy_task

BACKENDS = ["auto", "search", "smt", "milp"]
SLOW_SLOW = "(drive r1 a b) @slow\n(drive r1 b c) @slow\n(look r1 c)\n"


@pytest.mark.parametrize("backend", [*BACKENDS, "portfolio"])
@pytest.mark.parametrize("limit,changes", [(9, 1), (8, 2), (6, None)])
def test_toy_time_limits(backend: str, limit: int, changes: int | None) -> None:
    task = toy_task(PROBLEM.replace("(<= (time) 100)", f"(<= (time) {limit})"))
    plan = toy_plan(task, SLOW_SLOW)
    result = reconfigure(task, plan, 0, task.init, backend=backend)
    if changes is None:
        assert result.status is Answer.INFEASIBLE and result.plan is None
    else:
        assert result.status is Answer.RECONFIGURED and result.changed == changes and result.optimal
        assert result.plan is not None and predict(task, result.plan).status is Status.VALID


def test_already_valid_and_invalid_are_not_dmaps() -> None:
    task = toy_task()
    plan = toy_plan(task, SLOW_SLOW)
    assert reconfigure(task, plan, 0, task.init).status is Answer.ALREADY_VALID
    broken = toy_plan(task, "(drive r1 a b) @slow\n(look r1 c)\n")
    assert reconfigure(task, broken, 0, task.init).status is Answer.INVALID


def test_smt_names_the_conflicting_goal() -> None:
    task = toy_task(PROBLEM.replace("(<= (time) 100)", "(<= (time) 6)"))
    result = reconfigure(task, toy_plan(task, SLOW_SLOW), 0, task.init, backend="smt")
    assert result.status is Answer.INFEASIBLE
    assert "goal: (<= (time) 6)" in result.conflict


def test_invariant_analysis_proves_infeasibility_without_search() -> None:
    # power is only changed by the drives; once they are done the goal on power is a constant
    task = toy_task(PROBLEM.replace("(>= (power r1) 0)", "(>= (power r1) 95)"))
    plan = toy_plan(task, SLOW_SLOW)
    state = state_before(task, plan, 2, {})
    instance = Dmap(task, plan).at(2, state)
    assert instance.infeasible is not None and "power" in instance.infeasible
    assert instance.stats.invariant_fluents >= 1
    for backend in BACKENDS:
        result = reconfigure(task, plan, 2, state, backend=backend)
        assert result.status is Answer.INFEASIBLE


def test_optimise_a_final_layer_expression() -> None:
    from flexrr.lang.model import FluentTerm
    from flexrr.task.ground import compile_expression

    task = toy_task(PROBLEM.replace("(<= (time) 100)", "(<= (time) 11)"))
    plan = toy_plan(task, SLOW_SLOW)
    time_expr = compile_expression(task, FluentTerm("time", ()))
    for backend in BACKENDS:
        result = reconfigure(
            task, plan, 0, task.init, backend=backend, objective=("minimize", time_expr, "(time)")
        )
        assert result.status is Answer.RECONFIGURED and result.optimal, backend
        assert result.objective_value == pytest.approx(7.0), backend  # fast, fast: 2 + 4 + 1
        assert result.plan is not None and task.value(predict(task, result.plan).final_state, "(time)") == 7


NON_LINEAR = """
(define (domain speed) (:requirements :fluents) (:functions (v) (pos))
 (:action push :parameters () :precondition () :effect (and)
  :modalities ((soft :effect (increase (v) 1)) (hard :effect (increase (v) 2))))
 (:action coast :parameters () :precondition () :effect (increase (pos) (* (v) (v)))))
"""


def test_auto_falls_back_to_the_search_on_a_non_linear_dmap() -> None:
    problem = "(define (problem p) (:domain speed) (:init (= (v) 0) (= (pos) 0)) (:goal (>= (pos) 10)))"
    task = toy_task(problem, NON_LINEAR)
    plan = toy_plan(task, "(push) @soft\n(coast)\n(push) @soft\n(coast)\n")
    assert not Dmap(task, plan).at(0, task.init).linear
    assert reconfigure(task, plan, 0, task.init, backend="milp").status is Answer.UNSUPPORTED
    result = reconfigure(task, plan, 0, task.init, backend="auto")
    assert result.status is Answer.RECONFIGURED and result.changed == 1 and result.optimal
    assert result.detail.startswith("search")


@pytest.mark.parametrize("highs", [True, False])
@pytest.mark.parametrize("seed,power", [(7, 0.9), (10, 1.0), (8, 1.0)])  # 3, 5 changes; infeasible
def test_auto_hands_over_to_the_milp_when_the_search_gives_up(
    seed: int, power: float, highs: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without HiGHS (a default install: no [milp] extra) the search runs alone, and proves as much."""
    if not highs:
        monkeypatch.setattr("flexrr.recon.backends.auto.available", lambda: False)
    task, plan = chain_case(seed, 5)
    state = state_before(task, plan, 0, {"(power)": power})
    assert predict(task, plan, state, 0).status is Status.PARTIALLY_VALID
    best = brute_force(task, plan, 0, state)
    result = reconfigure(task, plan, 0, state, backend=AutoBackend(search_nodes=0))
    assert result.detail.startswith("milp" if highs else "search")
    if best is None:
        assert result.status is Answer.INFEASIBLE
    else:
        assert result.status is Answer.RECONFIGURED and result.changed == best and result.optimal


def test_the_milp_without_highs_says_which_extra() -> None:
    import sys

    from flexrr.recon.backends import milp

    saved = sys.modules.get("highspy")
    sys.modules["highspy"] = None  # type: ignore[assignment]
    try:
        assert not milp.available()
        task = toy_task(PROBLEM.replace("(<= (time) 100)", "(<= (time) 9)"))
        result = reconfigure(task, toy_plan(task, SLOW_SLOW), 0, task.init, backend="milp")
    finally:
        if saved is None:
            del sys.modules["highspy"]
        else:
            sys.modules["highspy"] = saved
    assert result.status is Answer.UNSUPPORTED and "flexrr[milp]" in result.detail


def test_modality_independent_fluents_become_layer_constants() -> None:
    # DriverLog: loading changes a truck's load and fuel rates in the same way in every modality
    task, plan = generated_case("driverlog", 4, 1)
    instance = Dmap(task, plan).at(0, task.init)
    assert set(instance.variables) == {"(fuel-used)", "(time-spent)"}
    assert instance.stats.determined_fluents >= 3
    for options in instance.choices:  # so every drive's fuel is a constant increment
        for choice in options:
            for v, e in choice.effects:
                assert isinstance(e, x.Linear) and e.terms == ((v, 1.0),), (choice.name, e)


@pytest.mark.parametrize("backend", BACKENDS)
def test_objective_on_a_fluent_the_modalities_cannot_change(backend: str) -> None:
    from flexrr.lang.expression import parse_expression
    from flexrr.task.ground import compile_expression

    task, plan = generated_case("driverlog", 4, 1)
    assert predict(task, plan).status is Status.PARTIALLY_VALID
    load = next(name for name in task.fluents if name.startswith("(load "))
    expr = compile_expression(task, parse_expression(load, task.domain, task.problem, where="test"))
    result = reconfigure(task, plan, 0, task.init, backend=backend, objective=("maximize", expr, load))
    assert result.status is Answer.RECONFIGURED and result.optimal and result.plan is not None
    assert result.objective_value == pytest.approx(task.value(predict(task, result.plan).final_state, load))


PROBLEMS = zeno_problems()


@pytest.mark.skipif(not PROBLEMS, reason="benchmarks not present")
@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
@given(data=st.data())
def test_backends_agree_with_brute_force(data: st.DataObject) -> None:
    problem = data.draw(st.sampled_from(PROBLEMS))
    task, plan = compacted_zeno(problem)
    start = data.draw(st.integers(max(0, len(plan) - 8), len(plan) - 1))
    planes = sorted(name for name in task.fluents if name.startswith("(fuel "))
    factors = {p: data.draw(st.floats(0.05, 1.5)) for p in planes}
    state = state_before(task, plan, start, factors)
    status = predict(task, plan, state, start).status
    assume(status is Status.PARTIALLY_VALID)
    _check_against_brute_force(task, plan, start, state)


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
@given(seed=st.integers(0, 10**6), sites=st.integers(2, 5), data=st.data())
def test_backends_agree_with_brute_force_on_random_chains(seed: int, sites: int, data: st.DataObject) -> None:
    task, plan = chain_case(seed, sites)
    start = data.draw(st.integers(0, len(plan) - 1))
    factors = {"(power)": data.draw(st.floats(0.3, 1.3)), "(time)": data.draw(st.floats(0.5, 2.0))}
    state = state_before(task, plan, start, factors)
    assume(predict(task, plan, state, start).status is Status.PARTIALLY_VALID)
    _check_against_brute_force(task, plan, start, state)


# Deviations of the observed state (factors, offsets) around the plan's tight goals.
RESOURCES = {
    "rover": ({}, {"(power r1)": (-20.0, 20.0), "(time)": (-3.0, 3.0)}),
    "driverlog": ({}, {"(time-spent)": (-4.0, 6.0), "(fuel-used)": (-8.0, 12.0)}),
}


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
@given(
    domain=st.sampled_from(sorted(RESOURCES)), size=st.integers(2, 7), seed=st.integers(0, 30), data=st.data()
)
def test_backends_agree_with_brute_force_on_generated_problems(
    domain: str, size: int, seed: int, data: st.DataObject
) -> None:
    task, plan = generated_case(domain, size, seed)
    first = max(0, len(plan) - 7)
    start = data.draw(st.one_of(st.just(first), st.integers(first, len(plan) - 1)))
    scales, shifts = RESOURCES[domain]
    factors = {name: data.draw(st.floats(*bounds)) for name, bounds in scales.items()}
    offsets = {name: data.draw(st.floats(*bounds)) for name, bounds in shifts.items()}
    state = state_before(task, plan, start, factors, offsets)
    assume(predict(task, plan, state, start).status is Status.PARTIALLY_VALID)
    _check_against_brute_force(task, plan, start, state)


def _check_against_brute_force(task: Task, plan: Plan, start: int, state: State) -> None:
    best = brute_force(task, plan, start, state)
    event("infeasible" if best is None else f"{best} change(s)")
    event(f"{len(plan) - start} step(s) to reconfigure")
    dmap = Dmap(task, plan)
    for backend in BACKENDS:
        result = reconfigure(task, plan, start, state, backend=backend, dmap=dmap)
        if best is None:
            assert result.status is Answer.INFEASIBLE, (backend, result.detail)
        else:
            assert result.status is Answer.RECONFIGURED, (backend, result.detail)
            assert result.plan is not None
            assert predict(task, result.plan, state, start).status is Status.VALID  # Theorem 1
            assert result.plan[:start] == plan[:start]
            assert [s.action for s in result.plan] == [s.action for s in plan]  # same causal structure
            assert result.changed == best, backend


@pytest.mark.parametrize(
    ("domain", "size", "seed"),
    [("rover", 12, 0), ("rover", 16, 2), ("driverlog", 6, 1), ("driverlog", 9, 0), ("zenotravel", 6, 0)],
)
def test_most_slack_keeps_the_fewest_changes_and_leaves_at_least_as_much_room(
    domain: str, size: int, seed: int
) -> None:
    from flexrr.recon.reconfigure import slack_objective

    task, plan = generated_case(domain, size, seed)
    plain = reconfigure(task, plan, 0, task.init, backend="milp")
    roomy = reconfigure(task, plan, 0, task.init, backend="milp", most_slack=True)
    assert plain.status is roomy.status
    if plain.status is not Answer.RECONFIGURED:
        return
    assert plain.plan is not None and roomy.plan is not None
    assert roomy.changed == plain.changed and roomy.optimal
    assert predict(task, roomy.plan).valid
    expression = slack_objective(task, predict(task, plain.plan).final_state, task.init)
    assert expression is not None
    room = [-expression.evaluate(predict(task, p).final_state.values) for p in (plain.plan, roomy.plan)]
    assert room[1] >= room[0] - 1e-6


def test_slack_objective_counts_each_goal_relative_to_what_the_plan_spends() -> None:
    from flexrr.recon.reconfigure import slack_objective

    task, plan = generated_case("rover", 12, 0)
    final = predict(task, plan).final_state
    expression = slack_objective(task, final, task.init)
    assert expression is not None
    inequalities = [c for c in task.goal.numeric if c.op != "="]
    assert inequalities
    # the objective is each moved goal's expression over how far the plan moves it, summed
    total = 0.0
    for c in inequalities:
        e = c.expr
        assert isinstance(e, x.Linear)
        scale = abs(e.evaluate(final.values) - e.evaluate(task.init.values))
        if scale > 1e-9:
            total += (1.0 if c.op in ("<", "<=") else -1.0) * e.evaluate(final.values) / scale
    assert expression.evaluate(final.values) == pytest.approx(total)
