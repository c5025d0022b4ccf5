"""PDDL 2.1 semantics of the simulator and Def. 10 classification, on toy tasks."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flexrr.simulate.apply import applicable_modalities, apply, is_applicable
from flexrr.simulate.predict import Status, predict
from flexrr.task.expr import Linear, NumCondition
from flexrr.task.task import State
from toy import toy_plan, toy_task


def test_static_fluents_fold_into_linear_forms() -> None:
    task = toy_task()
    drive = task.action_index["(drive r1 a b)"]
    fast = drive.modality("fast")
    assert fast is not None
    # (>= (power r1) (* 3 (dist a b))) with dist static: power - 30 >= 0
    cond = fast.preconditions[0].expr
    assert isinstance(cond, Linear)
    assert cond.const == -30 and cond.terms == ((task.fluent_ids["(power r1)"], 1.0),)
    # (dist a b) / (speed r1) is the constant 2
    time_effect = fast.effects[1].expr
    assert isinstance(time_effect, Linear) and time_effect.const == 2 and not time_effect.terms
    assert "(dist a b)" in task.static_values and "(dist a b)" not in task.fluent_ids


def test_reachability_keeps_only_reachable_actions() -> None:
    task = toy_task()
    assert "(drive r1 a b)" in task.action_index and "(drive r1 b c)" in task.action_index
    assert "(drive r1 a c)" not in task.action_index  # no road
    assert "(drive r1 c a)" not in task.action_index


def test_effects_read_the_state_before_the_action() -> None:
    task = toy_task()
    plan = toy_plan(task, "(swap)\n")
    after = apply(task.init, plan[0].action, plan[0].modality)
    assert task.value(after, "(x)") == 2 and task.value(after, "(y)") == 1


def test_scale_up_and_down() -> None:
    task = toy_task()
    plan = toy_plan(task, "(scale)\n")
    after = apply(task.init, plan[0].action, plan[0].modality)
    assert task.value(after, "(x)") == 3 and task.value(after, "(y)") == 1


def test_an_atom_added_and_deleted_stays_true() -> None:
    task = toy_task()
    plan = toy_plan(task, "(stay r1 a)\n")
    after = apply(task.init, plan[0].action, plan[0].modality)
    assert task.atom_ids["(in r1 a)"] in after.atoms


def test_division_by_zero_makes_the_action_inapplicable() -> None:
    task = toy_task()
    plan = toy_plan(task, "(ratio)\n" + PLAN)
    assert not is_applicable(task, task.init, plan[0].action, plan[0].modality)
    prediction = predict(task, plan)
    assert prediction.status is Status.PARTIALLY_VALID
    assert prediction.failure is not None and prediction.failure.step == 0


def test_undefined_value_makes_the_action_inapplicable() -> None:
    task = toy_task()
    power = task.fluent_ids["(power r1)"]
    values = list(task.init.values)
    values[power] = math.nan
    state = State(task.init.atoms, tuple(values))
    drive = task.action_index["(drive r1 a b)"]
    assert applicable_modalities(task, state, drive) == ()
    prediction = predict(task, toy_plan(task, PLAN), state)
    assert prediction.failure is not None and prediction.failure.kind == "undefined"
    assert prediction.failure.undefined == ("(power r1)",)


def test_negative_precondition() -> None:
    task = toy_task()
    busy = task.atom_ids.get("(busy r1)")
    drive = task.action_index["(drive r1 a b)"]
    assert busy is not None and busy in drive.pre_neg
    state = State(task.init.atoms | {busy}, task.init.values)
    assert applicable_modalities(task, state, drive) == ()


@pytest.mark.parametrize(
    "op,value,holds",
    [
        (">=", -1e-12, True),
        (">=", -1e-6, False),
        (">", 1e-12, False),
        (">", 1e-6, True),
        ("<=", 1e-12, True),
        ("<", -1e-12, False),
        ("<", -1e-6, True),
        ("=", 5e-10, True),
        ("=", 2e-9, False),
    ],
)
def test_tolerance(op: str, value: float, holds: bool) -> None:
    cond = NumCondition(Linear(value), op, "test")
    assert cond.holds((), 1e-9) is holds


def test_negation_of_a_comparison_is_its_complement_under_tolerance() -> None:
    pairs = [("<", ">="), ("<=", ">"), (">", "<="), (">=", "<")]
    for value in (-1.0, -1e-9, -5e-10, 0.0, 5e-10, 1e-9, 1.0):
        for a, b in pairs:
            assert NumCondition(Linear(value), a, "").holds((), 1e-9) != NumCondition(
                Linear(value), b, ""
            ).holds((), 1e-9)


PLAN = "(drive r1 a b) @slow\n(drive r1 b c) @fast\n(look r1 c)\n"


def test_classification_valid() -> None:
    task = toy_task()
    prediction = predict(task, toy_plan(task, PLAN))
    assert prediction.status is Status.VALID and prediction.failure is None
    # power 100 - 10 - 60 = 30; time 4 + 4 + 1 = 9
    assert task.value(prediction.final_state, "(power r1)") == 30
    assert task.value(prediction.final_state, "(time)") == 9


def test_classification_partially_valid_on_a_numeric_goal() -> None:
    task = toy_task(PROBLEM_GOAL_TIME := PROBLEM_TEMPLATE.format(goal="(<= (time) 5)"))
    assert "time" in PROBLEM_GOAL_TIME
    prediction = predict(task, toy_plan(task, PLAN))
    assert prediction.status is Status.PARTIALLY_VALID
    assert prediction.failure is not None and prediction.failure.step is None
    assert prediction.failure.condition == "(<= (time) 5)"


def test_classification_partially_valid_on_a_numeric_precondition() -> None:
    task = toy_task(PROBLEM_TEMPLATE.format(goal="(>= (time) 0)").replace("(power r1) 100", "(power r1) 50"))
    prediction = predict(task, toy_plan(task, PLAN))
    assert prediction.status is Status.PARTIALLY_VALID
    assert prediction.failure is not None and prediction.failure.step == 1
    assert prediction.failure.condition == "(>= (power r1) (* 3 (dist b c)))"


def test_classification_invalid_when_a_later_propositional_precondition_fails() -> None:
    task = toy_task(PROBLEM_TEMPLATE.format(goal="(>= (time) 0)").replace("(power r1) 100", "(power r1) 50"))
    prediction = predict(task, toy_plan(task, PLAN + "(drive r1 a b) @slow\n"))
    assert prediction.status is Status.INVALID
    assert prediction.failure is not None and prediction.failure.step == 3
    assert prediction.failure.condition == "(in r1 a)"


def test_classification_invalid_when_the_propositional_goal_fails() -> None:
    task = toy_task()
    prediction = predict(task, toy_plan(task, "(drive r1 a b) @slow\n"))
    assert prediction.status is Status.INVALID
    assert prediction.failure is not None and prediction.failure.step is None
    assert prediction.failure.condition == "(seen c)"


def test_prediction_from_a_later_step_and_state() -> None:
    task = toy_task()
    plan = toy_plan(task, PLAN)
    s1 = apply(task.init, plan[0].action, plan[0].modality)
    full = predict(task, plan)
    tail = predict(task, plan, s1, start=1, trace=True)
    assert tail.final_state == full.final_state
    assert tail.trace is not None and len(tail.trace) == 3 and tail.trace[0] == s1


def test_unreachable_plan_step_is_reported_not_crashed() -> None:
    task = toy_task()
    prediction = predict(task, toy_plan(task, "(drive r1 a c) @slow\n(look r1 c)\n"))
    assert prediction.status is Status.INVALID
    assert prediction.failure is not None and prediction.failure.condition == "(road a c)"


PROBLEM_TEMPLATE = """
(define (problem toy-2) (:domain toy-rover)
 (:objects r1 - robot a b c - site)
 (:init (in r1 a) (road a b) (road b c)
        (= (power r1) 100) (= (time) 0) (= (dist a b) 10) (= (dist b c) 20) (= (speed r1) 5)
        (= (x) 1) (= (y) 2) (= (k) 0))
 (:goal (and (seen c) {goal})))
"""


_SCALE_DOMAIN = """(define (domain shrink) (:requirements :typing :fluents)
 (:predicates (done))
 (:functions (a) (b) (k))
 (:action halve :parameters () :precondition (and) :effect (and (done) (scale-down (a) (b))))
 (:action never :parameters () :precondition (and) :effect (and (done) (scale-down (a) (k)))))"""


def _shrink(b: float) -> object:
    from flexrr.lang.load import domain_from_text, problem_from_text
    from flexrr.task.ground import ground

    domain = domain_from_text(_SCALE_DOMAIN)
    problem = problem_from_text(
        f"(define (problem p) (:domain shrink) (:init (= (a) 8) (= (b) {b}) (= (k) 0)) (:goal (done)))",
        domain,
    )
    return ground(domain, problem)


def test_scaling_down_by_zero_makes_the_action_inapplicable_everywhere() -> None:
    """SPEC §3: division by zero makes the action inapplicable, for ``(scale-down f e)`` as for ``/``.

    The simulator, the planner's successor generator and the kernels agree: with (b) = 0 the step cannot
    run; with (b) = 2 it halves (a). A constant zero divisor (static (k) = 0) never runs.
    """
    from flexrr.kernel.monitor import classify
    from flexrr.kernel.regress import compute_kernels
    from flexrr.lang.planfile import parse_plan_text
    from flexrr.plan.planner import relaxed_task
    from flexrr.plan.step import applicable
    from flexrr.task.plan import bind_plan

    for b, runs in ((0.0, False), (2.0, True)):
        task = _shrink(b)
        plan = bind_plan(task, parse_plan_text("(halve)"))  # type: ignore[arg-type]
        step = plan[0]
        assert is_applicable(task, task.init, step.action, step.modality) is runs  # type: ignore[arg-type]
        prediction = predict(task, plan, task.init)  # type: ignore[arg-type]
        assert prediction.valid is runs
        if not runs:
            assert prediction.failure is not None and "divides by zero" in prediction.failure.describe()
        else:
            assert task.value(prediction.final_state, "(a)") == 4  # type: ignore[attr-defined]
        names = {op.action.name for op in applicable(relaxed_task(task), task.init)}  # type: ignore[arg-type]
        assert ("(halve)" in names) is runs
        assert "(never)" not in names
        kernels = compute_kernels(task, plan)  # type: ignore[arg-type]
        assert classify(kernels, task.init, 0) is prediction.status


# ---------------------------------------------------------------- PDDL 2.1: only assign may change an undefined fluent

_UNDEF_DOMAIN = """(define (domain undef) (:requirements :typing :fluents)
 (:predicates (done))
 (:functions (a) (u) (b))
 (:action go :parameters () :precondition (and) :effect (done)
  :modalities ((bump :precondition (and) :effect ({bump}))
               (plain :precondition (and) :effect (increase (a) 1))))
 (:action peek :parameters () :precondition (>= (u) 0) :effect (done)))"""
# ``peek`` reads (u): an undefined fluent that nothing reads would be an accumulator, started at 0
# (flexrr.lang.accumulators).


def _undef_task(bump: str, init: str = "(= (a) 0) (= (b) 0)") -> object:
    from flexrr.lang.load import domain_from_text, problem_from_text
    from flexrr.task.ground import ground

    domain = domain_from_text(_UNDEF_DOMAIN.format(bump=bump))
    problem = problem_from_text(
        f"(define (problem p) (:domain undef) (:init {init}) (:goal (and (done) (>= (a) 0))))", domain
    )
    return ground(domain, problem)


@pytest.mark.parametrize(
    "bump, runs",
    [
        ("increase (u) 1", False),  # (u) is undefined: PDDL 2.1 makes this an error
        ("decrease (u) 1", False),
        ("scale-up (u) 2", False),
        ("assign (u) 1", True),  # an assignment gives it a value
        ("scale-down (a) (b)", False),  # SPEC §3: scaling down by zero
        ("increase (a) (b)", True),
    ],
)
def test_the_simulator_the_planner_the_kernels_and_recon_agree_on_what_cannot_run(
    bump: str, runs: bool
) -> None:
    """A step that changes an undefined fluent other than by assign, or scales down by zero, cannot run.

    The simulator, the predictor, the planner's successors, the kernels and ReCon agree: the plan in
    modality ``bump`` is valid exactly when the step can run; when it cannot, every ReCon backend
    reconfigures it to ``plain``.
    """
    from flexrr.kernel.monitor import classify
    from flexrr.kernel.regress import compute_kernels
    from flexrr.lang.planfile import parse_plan_text
    from flexrr.plan.planner import plan as find_plan
    from flexrr.plan.planner import relaxed_task
    from flexrr.plan.step import applicable
    from flexrr.recon.backends import BACKEND_NAMES
    from flexrr.recon.reconfigure import reconfigure
    from flexrr.recon.result import Answer
    from flexrr.task.plan import bind_plan

    task: Any = _undef_task(bump)
    plan = bind_plan(task, parse_plan_text("(go) @bump"))
    step = plan[0]
    assert is_applicable(task, task.init, step.action, step.modality) is runs
    prediction = predict(task, plan, task.init)
    assert prediction.valid is runs
    assert predict(task, plan, task.init, trace=True).status is prediction.status  # the slow path agrees
    if not runs:
        assert prediction.status is Status.PARTIALLY_VALID and prediction.failure is not None
        assert prediction.failure.step == 0
    mods = {op.modality.name for op in applicable(relaxed_task(task), task.init)}
    assert ("bump" in mods) is runs and "plain" in mods
    assert classify(compute_kernels(task, plan), task.init, 0) is prediction.status
    found = find_plan(task, timeout_s=10.0)
    assert predict(task, found.plan, task.init).valid
    for backend in BACKEND_NAMES:
        result = reconfigure(task, plan, 0, task.init, backend=backend, timeout_s=10.0)
        if runs:
            assert result.status is Answer.ALREADY_VALID, (backend, result)
        else:
            assert result.status is Answer.RECONFIGURED, (backend, result)
            assert result.plan is not None and result.plan[0].modality.name == "plain"


def test_an_undefined_fluent_assigned_first_can_then_be_increased() -> None:
    from flexrr.kernel.monitor import classify
    from flexrr.kernel.regress import compute_kernels
    from flexrr.lang.load import domain_from_text, problem_from_text
    from flexrr.lang.planfile import parse_plan_text
    from flexrr.task.ground import ground
    from flexrr.task.plan import bind_plan

    text = """(define (domain seq) (:requirements :fluents) (:predicates (done)) (:functions (u))
     (:action init :parameters () :precondition (and) :effect (assign (u) 0))
     (:action bump :parameters () :precondition (and) :effect (and (done) (increase (u) 1))))"""
    domain = domain_from_text(text)
    problem = problem_from_text(
        "(define (problem p) (:domain seq) (:init) (:goal (and (done) (>= (u) 1))))", domain
    )
    task = ground(domain, problem)
    for plan_text, valid in (("(init)\n(bump)", True), ("(bump)", False), ("(init)\n(bump)\n(bump)", True)):
        plan = bind_plan(task, parse_plan_text(plan_text))
        prediction = predict(task, plan)
        assert prediction.valid is valid, plan_text
        assert classify(compute_kernels(task, plan), task.init, 0) is prediction.status


INVALID = Path(__file__).parent / "invalid"
ERRORS_BASE = Path(__file__).parent / "errors" / "base"


@pytest.mark.parametrize(
    "problem, state",
    [(INVALID / "undefined_fluent.pddl", None), (ERRORS_BASE / "problem.pddl", INVALID / "null_power.json")],
    ids=["problem leaves it undefined", "state leaves it undefined"],
)
def test_a_step_reading_a_fluent_the_input_leaves_undefined_is_an_invalid_plan(
    problem: Path, state: Path | None
) -> None:
    """Not bad input (exit 2) but a plan that is not valid: exit 1, status invalid and why, JSON on stdout."""
    from conftest import run_cli

    args = ["validate", str(ERRORS_BASE / "domain.pddl"), str(problem), str(ERRORS_BASE / "plan.plan")]
    if state is not None:
        args += ["--state", str(state)]
    code, out, err = run_cli(*args, "--json")
    assert code == 1, err
    doc = json.loads(out)
    assert doc["status"] == "invalid"
    assert doc["failure"]["step"] == 0 and doc["failure"]["kind"] == "undefined"
    assert doc["failure"]["undefined"] == ["(power r1)"]
    code, out, _ = run_cli(*args)
    assert code == 1 and "invalid" in out and "(power r1)" in out


_MIXED_DOMAIN = """(define (domain mixed) (:requirements :typing :fluents)
 (:predicates (done))
 (:functions (a) (u) (b))
 (:action s1 :parameters () :precondition (and) :effect (done)
  :modalities ((grow :precondition (and) :effect (increase (u) 1))
               (set :precondition (and) :effect (assign (u) (a)))
               (halve :precondition (and) :effect (scale-down (a) (b)))))
 (:action s2 :parameters () :precondition (and) :effect (done)
  :modalities ((use :precondition (>= (u) 0) :effect (decrease (a) 1))
               (skip :precondition (and) :effect (increase (b) 1)))))"""


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    values=st.lists(st.sampled_from([math.nan, 0.0, 1.0, -1.0, 2.0]), min_size=3, max_size=3),
    modalities=st.tuples(st.sampled_from(["grow", "set", "halve"]), st.sampled_from(["use", "skip"])),
)
def test_recon_agrees_with_the_predictor_on_undefined_and_zero_values(
    values: list[float], modalities: tuple[str, str]
) -> None:
    """Every backend: reconfigured plans are valid by the predictor, with the fewest changes; 'infeasible'
    only when no modalities make the plan valid (brute force) — on states with undefined fluents and zeros."""
    from flexrr.lang.load import domain_from_text, problem_from_text
    from flexrr.lang.planfile import parse_plan_text
    from flexrr.recon.backends import BACKEND_NAMES
    from flexrr.recon.reconfigure import reconfigure
    from flexrr.recon.result import Answer
    from flexrr.task.ground import ground
    from flexrr.task.plan import bind_plan
    from recon_cases import brute_force

    domain = domain_from_text(_MIXED_DOMAIN)
    problem = problem_from_text(
        "(define (problem p) (:domain mixed) (:init (= (a) 1) (= (b) 1) (= (u) 0)) (:goal (and (done) (>= (a) -5))))",
        domain,
    )
    task = ground(domain, problem)
    state = State(task.init.atoms, tuple(values))
    plan = bind_plan(task, parse_plan_text(f"(s1) @{modalities[0]}\n(s2) @{modalities[1]}"))
    best = brute_force(task, plan, 0, state)
    for backend in BACKEND_NAMES:
        result = reconfigure(task, plan, 0, state, backend=backend, timeout_s=10.0)
        if best is None:
            assert result.status in (Answer.INFEASIBLE, Answer.UNSUPPORTED), (backend, result)
        elif best == 0:
            assert result.status is Answer.ALREADY_VALID, (backend, result)
        else:
            assert result.status in (Answer.RECONFIGURED, Answer.UNSUPPORTED), (backend, result)
            if result.status is Answer.RECONFIGURED:
                assert result.plan is not None and predict(task, result.plan, state).valid
                assert result.changed == best, (backend, result)
