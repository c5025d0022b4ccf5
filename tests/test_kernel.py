"""Numeric kernels (Ch. 8): Prop. 5 and Def. 17 against the predictor, the thesis' examples, safe modalities,
incremental kernels, kernel replanning and the ``kernel`` command.

The property tests draw states on and off the nominal trajectory of a plan:
unchanged, with fluents scaled, with a fluent set exactly onto a bound of
the kernel and moved by less or more than the tolerance, with an atom
flipped, with a fluent undefined. Each is compared with the predictor at
every step of the plan: S ⊨ Kʲ ⇔ simulating πⱼ from S reaches the goal, and
the kernel's classification is the predictor's.
"""

from __future__ import annotations

import json
import math
import random
from collections.abc import Callable
from functools import cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, currently_in_test_context, event, given, settings
from hypothesis import strategies as st

import flexrr.cli.main as cli
from conftest import BENCHMARKS, run_cli
from flexrr import domains
from flexrr.kernel.kernel import Comparison, Kernel, KernelSet, NumKernel, PropKernel
from flexrr.kernel.monitor import check, classify
from flexrr.kernel.normal import simplify
from flexrr.kernel.notation import comparison, kernel_lines
from flexrr.kernel.regress import compute_kernels, prepend, reconfigured
from flexrr.kernel.replan import RepairStatus, ReplanOptions, kernel_goal, kernel_replan, replan_from_scratch
from flexrr.kernel.safe import safe_modalities
from flexrr.kernel.shortcut import shortcut
from flexrr.kernel.substitute import compose, substitute
from flexrr.lang.load import domain_from_text, load_domain, load_problem, problem_from_text
from flexrr.lang.planfile import parse_plan_text, read_plan_file
from flexrr.simulate.apply import apply, is_applicable
from flexrr.simulate.predict import Status, predict
from flexrr.task.expr import Linear, NonLinear
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, Step, bind_plan
from flexrr.task.stateio import read_observation, state_from_observation
from flexrr.task.task import State, Task
from recon_cases import chain_case

PROPERTY = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# ---------------------------------------------------------------- builders


def make_task(domain: str, problem: str) -> Task:
    dom = domain_from_text(domain, "kernel-domain.pddl")
    return ground(dom, problem_from_text(problem, dom, "kernel-problem.pddl"))


def make_plan(task: Task, text: str) -> Plan:
    return bind_plan(task, parse_plan_text(text, "kernel.plan"), "kernel.plan")


def trajectory(task: Task, plan: Plan, state: State | None = None) -> list[State]:
    """The states before each step and after the last, applying the steps without checks."""
    states = [task.init if state is None else state]
    for s in plan:
        states.append(apply(states[-1], s.action, s.modality))
    return states


def agree_everywhere(task: Task, kernels: KernelSet, state: State) -> list[Status]:
    """Assert Prop. 5 and Def. 17 for ``state`` observed before every step; return the statuses."""
    statuses = []
    for j in range(len(kernels.plan) + 1):
        expected = predict(task, kernels.plan, state, j).status
        assert classify(kernels, state, j) is expected, (j, state, kernels.kernels[j])
        assert kernels.kernels[j].holds(state, task.tolerance) == (expected is Status.VALID)
        statuses.append(expected)
    if currently_in_test_context():  # called from plain tests too
        for status in sorted({s.value for s in statuses}):
            event(f"some step {status}")
    return statuses


OFFSETS = (0.0, 3e-10, -3e-10, 5e-9, -5e-9, 1e-6, -1e-6, 0.01, -0.01, 1.0, -1.0)
FACTORS = (0.0, 0.5, 0.9, 0.99, 1.01, 1.1, 2.0, -1.0)


def perturbed(data: st.DataObject, task: Task, kernels: KernelSet, states: list[State]) -> State:
    """A state drawn near the plan's trajectory: off it, on a kernel bound, with an atom or a value changed."""
    i = data.draw(st.integers(0, len(states) - 1), label="near step")
    state = states[i]
    values = list(state.values)
    atoms = set(state.atoms)
    for _ in range(data.draw(st.integers(0, 3), label="changes")):
        kind = data.draw(st.sampled_from(["scale", "bound", "bound", "atom", "undefined", "shift"]))
        if kind == "scale" and values:
            f = data.draw(st.integers(0, len(values) - 1))
            values[f] *= data.draw(st.sampled_from(FACTORS))
        elif kind == "shift" and values:
            f = data.draw(st.integers(0, len(values) - 1))
            values[f] += data.draw(st.floats(-50, 50, allow_nan=False))
        elif kind == "bound":
            j = data.draw(st.integers(0, len(kernels.plan)), label="kernel")
            linear = [
                c for c in kernels.kernels[j].num.comparisons if isinstance(c.expr, Linear) and c.expr.terms
            ]
            if linear:
                c = data.draw(st.sampled_from(linear))
                assert isinstance(c.expr, Linear)
                f, coef = data.draw(st.sampled_from(c.expr.terms))
                e = c.expr.evaluate(values)
                if not math.isnan(e):
                    values[f] -= e / coef  # exactly on the bound, up to rounding
                    values[f] += data.draw(st.sampled_from(OFFSETS))
        elif kind == "atom" and task.atoms:
            atoms ^= {data.draw(st.integers(0, len(task.atoms) - 1))}
        elif kind == "undefined" and values:
            values[data.draw(st.integers(0, len(values) - 1))] = math.nan
    return State(frozenset(atoms), tuple(values))


# ---------------------------------------------------------------- the thesis' examples (§8.2.1, §8.3.2)

EXAMPLES = """
(define (domain kernel-examples) (:requirements :fluents)
 (:functions (power) (f1) (f2))
 (:action drive :parameters () :precondition () :effect (decrease (power) 5))
 (:action drive7 :parameters () :precondition (>= (power) 7) :effect (decrease (power) 5))
 (:action a :parameters () :precondition (and (> (f1) 5) (< (f2) 4)) :effect (and (increase (f1) 5) (increase (f2) 8))))
"""


def _examples(goal: str, init: str = "(= (power) 20) (= (f1) 6) (= (f2) -6)") -> Task:
    return make_task(
        EXAMPLES, f"(define (problem e) (:domain kernel-examples) (:init {init}) (:goal {goal}))"
    )


@pytest.mark.parametrize("action", ["drive", "drive7"])
def test_power_example_of_8_2_1(action: str) -> None:
    task = _examples("(> (power) 7)")
    kernels = compute_kernels(task, make_plan(task, f"({action})"))
    assert kernel_lines(task, kernels.kernels[0]) == ["(power) > 12"]
    assert kernel_lines(task, kernels.kernels[1]) == ["(power) > 7"]
    fid = task.fluent_ids["(power)"]
    for power, holds in ((12.5, True), (12.0, False), (12 + 2e-9, True), (12 + 5e-10, False), (7.5, False)):
        values = list(task.init.values)
        values[fid] = power
        state = State(task.init.atoms, tuple(values))
        assert kernels.kernels[0].holds(state, task.tolerance) is holds
        assert (predict(task, kernels.plan, state).status is Status.VALID) is holds


def test_f1_f2_example_of_8_3_2() -> None:
    task = _examples("(and (> (f1) 10) (< (f2) 4))")
    kernels = compute_kernels(task, make_plan(task, "(a)"))
    assert kernel_lines(task, kernels.kernels[0]) == ["(f1) > 5", "(f2) < -4"]
    # the thesis' witness f1 = 6, f2 = -6 satisfies it, and the plan reaches the goal from it
    assert kernels.kernels[0].holds(task.init, task.tolerance)
    assert predict(task, kernels.plan, task.init).status is Status.VALID
    # before simplification: the four comparisons of (C ⊕ eff(a, m)) ∪ pre(a, m)
    step = kernels.plan[0]
    sigma = compose(step.modality.effects)
    raw = [Comparison(c.expr, c.op, 0, c.text) for c in step.modality.preconditions]
    raw += [Comparison(substitute(c.expr, sigma), c.op, None, c.text) for c in task.goal.numeric]
    assert len(raw) == 4
    assert [comparison(task, c) for c in raw] == ["(f1) > 5", "(f2) < 4", "(f1) > 5", "(f2) < -4"]


# ---------------------------------------------------------------- simplification and notation


def _cmp(expr: Linear | NonLinear, op: str) -> Comparison:
    return Comparison(expr, op, None, f"({op} e 0)")


X, Y = 0, 1


def test_simplify_keeps_the_tighter_bound_with_the_tolerance() -> None:
    tol = 1e-9
    ge3 = _cmp(Linear(-3.0, ((X, 1.0),)), ">=")
    gt5 = _cmp(Linear(-5.0, ((X, 1.0),)), ">")
    ge5 = _cmp(Linear(-5.0, ((X, 1.0),)), ">=")
    assert simplify([ge3, gt5], tol) == ((gt5,), None)
    assert simplify([gt5, ge3], tol) == ((gt5,), None)
    assert simplify([ge5, gt5], tol) == ((gt5,), None)  # same threshold: the strict one is tighter
    # proportional expressions are the same bound: 2x ≥ 8 is x ≥ 4
    two_x = _cmp(Linear(-8.0, ((X, 2.0),)), ">=")
    assert simplify([ge3, two_x], tol) == ((two_x,), None)
    # a negative factor makes an upper bound: -x + 10 >= 0 is x <= 10; both bounds are kept
    le10 = _cmp(Linear(10.0, ((X, -1.0),)), ">=")
    assert simplify([le10, ge3], tol) == ((ge3, le10), None)  # a group lists its lower bound first
    # different expressions are not merged
    y = _cmp(Linear(-3.0, ((Y, 1.0),)), ">=")
    assert simplify([ge3, y], tol) == ((ge3, y), None)


def test_simplify_decides_constants_and_contradictions() -> None:
    tol = 1e-9
    true, false = _cmp(Linear(1.0), ">"), _cmp(Linear(-1.0), ">")
    assert simplify([true], tol) == ((), None)
    kept, reason = simplify([true, false], tol)
    assert kept == () and reason is not None and "cannot hold from any state" in reason
    kept, reason = simplify([_cmp(Linear(math.nan), ">=")], tol)
    assert reason is not None and "undefined" in reason
    # x > 5 and x < 5 leave nothing; x >= 5 and x <= 5 leave x = 5
    gt5, lt5 = _cmp(Linear(-5.0, ((X, 1.0),)), ">"), _cmp(Linear(-5.0, ((X, 1.0),)), "<")
    assert simplify([gt5, lt5], tol)[1] is not None
    ge5, le5 = _cmp(Linear(-5.0, ((X, 1.0),)), ">="), _cmp(Linear(-5.0, ((X, 1.0),)), "<=")
    assert simplify([ge5, le5], tol) == ((ge5, le5), None)
    # an equality is both bounds; a looser bound beside it is dropped
    eq = _cmp(Linear(-5.0, ((X, 1.0),)), "=")
    assert simplify([ge5, eq, _cmp(Linear(-3.0, ((X, 1.0),)), ">=")], tol) == ((ge5, eq), None)
    # non-linear comparisons are kept, once
    nl = _cmp(NonLinear("*", (Linear(0.0, ((X, 1.0),)), Linear(0.0, ((Y, 1.0),)))), ">")
    assert simplify([nl, nl], tol) == ((nl,), None)


def test_notation_flips_a_negative_leading_coefficient() -> None:
    task = make_task(
        "(define (domain n) (:requirements :fluents) (:functions (x) (y)) (:action a :parameters () "
        ":precondition () :effect (and (increase (x) 1) (increase (y) 1))))",
        "(define (problem n) (:domain n) (:init (= (x) 0) (= (y) 0)) (:goal (and)))",
    )
    x, y = task.fluent_ids["(x)"], task.fluent_ids["(y)"]
    assert comparison(task, _cmp(Linear(10.0, ((x, -1.0),)), ">=")) == "(x) <= 10"
    assert comparison(task, _cmp(Linear(-4.5, ((x, 2.0), (y, -1.0))), ">")) == "2*(x) - (y) > 4.5"
    prod = NonLinear(
        "+", (NonLinear("*", (Linear(0.0, ((x, 1.0),)), Linear(0.0, ((y, 1.0),)))), Linear(-3.0))
    )
    assert comparison(task, _cmp(prod, "<")) == "(x) * (y) < 3"


def test_invariants_are_checked_where_objects_are_made() -> None:
    with pytest.raises(ValueError, match="operator"):
        Comparison(Linear(0.0), "!=", None, "")
    with pytest.raises(ValueError, match="both true and false"):
        PropKernel(frozenset({1}), frozenset({1}))
    PropKernel(frozenset({1}), frozenset({1}), "impossible anyway")
    with pytest.raises(ValueError, match="sorted"):
        NumKernel((), (2, 1))
    task = _examples("(> (power) 7)")
    plan = make_plan(task, "(drive)")
    kernels = compute_kernels(task, plan)
    with pytest.raises(ValueError, match="kernels"):
        KernelSet(task, plan, task.goal, kernels.kernels[:1])


# ---------------------------------------------------------------- a domain that exercises every effect

LAB = """
(define (domain lab) (:requirements :fluents :negative-preconditions)
 (:predicates (p) (q) (r))
 (:functions (x) (y) (z) (w))
 (:action a1 :parameters () :precondition (p) :effect (and (q) (not (p)) (increase (x) (y))))
 (:action a2 :parameters () :precondition (not (q)) :effect (and (p) (assign (y) (* (x) 2))))
 (:action a3 :parameters () :precondition (q) :effect (and (not (q)) (scale-up (x) (y))))
 (:action a4 :parameters () :precondition () :effect (scale-down (y) (z)))
 (:action a5 :parameters () :precondition (>= (x) 1) :effect (and (decrease (x) 1) (increase (w) (* (x) (z)))))
 (:action a6 :parameters () :precondition () :effect (and (r) (assign (z) 0)))
 (:action a7 :parameters () :precondition (and (r) (> (/ (x) (y)) 0)) :effect (not (r)))
 (:action a8 :parameters () :precondition () :effect (and (increase (z) 1) (assign (w) (+ (x) (y)))))
 (:action a9 :parameters () :precondition (not (r)) :effect (and (r) (not (r)) (not (p))))
 (:action a10 :parameters () :precondition (= (w) 3) :effect (and (assign (x) (w)) (increase (x) 2)))
 (:action a11 :parameters () :precondition () :effect (scale-up (z) 0))
 (:action a12 :parameters () :precondition () :effect (scale-down (w) 0))
 (:action a13 :parameters () :precondition (<= (+ (x) (y)) 10) :effect (and (assign (x) (y)) (assign (y) (x))))
 (:action a14 :parameters () :precondition (< (* (z) (z)) 4)
  :effect (and (increase (x) (/ (y) 2)) (decrease (y) (/ (z) (w)))))
 (:action a15 :parameters () :precondition (> (- (x) (* 2 (y))) -5) :effect (and (scale-up (w) 2) (assign (z) (- (w) (x)))))
 (:action a16 :parameters () :precondition () :effect (and (scale-down (x) 4) (increase (x) (z)) (scale-up (x) 3))))
"""
LAB_GOALS = (
    "(and (q) (>= (x) 0))",
    "(and (not (r)) (> (w) 1) (< (x) 8))",
    "(and (p) (= (y) 4))",
    "(>= (/ (w) (z)) 0.5)",
    "(and (<= (* (x) (y)) 6) (r))",
    "(and (> (z) -3) (not (q)) (<= (x) (y)))",
    "(and)",
)
POOL = (math.nan, 0.0, 1.0, -1.0, 2.0, 0.5, 3.0, 4.0, -2.0, 6.0)


@cache
def lab_task(goal: str) -> Task:
    init = "(p) (= (x) 1) (= (y) 2) (= (z) 1) (= (w) 3)"
    return make_task(LAB, f"(define (problem lab) (:domain lab) (:init {init}) (:goal {goal}))")


def lab_plan(task: Task, names: list[str]) -> Plan:
    return make_plan(task, "\n".join(f"({n})" for n in names))


def _lab_value() -> st.SearchStrategy[float]:
    return st.one_of(st.sampled_from(POOL), st.floats(-6, 6, allow_nan=False))


@PROPERTY
@given(
    goal=st.sampled_from(LAB_GOALS),
    names=st.lists(st.sampled_from([f"a{k}" for k in range(1, 17)]), max_size=7),
    atoms=st.sets(st.sampled_from(["(p)", "(q)", "(r)"])),
    values=st.lists(_lab_value(), min_size=4, max_size=4),
)
def test_prop5_every_effect_undefined_values_and_division_by_zero(
    goal: str, names: list[str], atoms: set[str], values: list[float]
) -> None:
    task = lab_task(goal)
    kernels = compute_kernels(task, lab_plan(task, names))
    state = State(frozenset(task.atom_ids[a] for a in atoms if a in task.atom_ids), tuple(values))
    agree_everywhere(task, kernels, state)


def _lab(goal: str, names: list[str], **values: float) -> tuple[Task, KernelSet, State]:
    task = lab_task(goal)
    kernels = compute_kernels(task, lab_plan(task, names))
    vals = list(task.init.values)
    for name, v in values.items():
        vals[task.fluent_ids[f"({name})"]] = v
    return task, kernels, State(task.init.atoms, tuple(vals))


def _numeric(task: Task, kernel: Kernel) -> list[str]:
    return [comparison(task, c) for c in kernel.num.comparisons]


def test_assign_swap_is_regressed_exactly() -> None:
    # a13 swaps x and y (both right-hand sides read the state before); the goal x <= y becomes y <= x
    task, kernels, _ = _lab("(and (> (z) -3) (not (q)) (<= (x) (y)))", ["a13"])
    assert _numeric(task, kernels.kernels[0]) == ["(x) + (y) <= 10", "(z) > -3", "(x) - (y) >= 0"]


def test_effects_on_one_fluent_apply_in_order() -> None:
    # a16: x := (x / 4 + z) * 3, every right-hand side read before the step
    task, kernels, _ = _lab("(and (> (z) -3) (not (q)) (<= (x) (y)))", ["a16"])
    assert _numeric(task, kernels.kernels[0]) == ["(z) > -3", "0.75*(x) - (y) + 3*(z) <= 0"]


def test_scale_up_by_a_fluent_stays_non_linear_and_is_evaluated() -> None:
    task, kernels, _ = _lab("(and (q) (>= (x) 0))", ["a1", "a2", "a3", "a1"], x=1.0, y=2.0)
    kernel = kernels.kernels[2]  # before a3: x := x * y, then a1: x += y
    assert any(isinstance(c.expr, NonLinear) for c in kernel.num.comparisons)
    assert _numeric(task, kernel) == ["(y) + (x) * (y) >= 0"]


def test_undefined_fluent_fails_unless_assigned_first() -> None:
    # a2 assigns y from x: an undefined y before a2 is fine, an undefined x is not
    task, kernels, state = _lab("(and (p) (= (y) 4))", ["a2"], x=2.0, y=math.nan)
    assert kernels.kernels[0].num.defined == (task.fluent_ids["(x)"],)
    assert classify(kernels, state, 0) is Status.VALID is predict(task, kernels.plan, state).status
    _, _, bad = _lab("(and (p) (= (y) 4))", ["a2"], x=math.nan)
    assert classify(kernels, bad, 0) is Status.PARTIALLY_VALID is predict(task, kernels.plan, bad).status
    report = check(kernels, bad, 0)
    assert report.undefined == (task.fluent_ids["(x)"],)


def test_undefined_value_read_only_by_an_effect_fails() -> None:
    # a8 reads x and y into w; the goal does not read w, yet an undefined x makes a8 inapplicable
    task, kernels, state = _lab("(and)", ["a8"], x=math.nan)
    assert kernels.kernels[0].num.comparisons == ()
    assert classify(kernels, state, 0) is Status.PARTIALLY_VALID is predict(task, kernels.plan, state).status


def test_division_by_zero() -> None:
    # a12 scales w down by the constant 0: the step can never run (SPEC §3), whatever reads w later
    for goal in ("(and (not (r)) (> (w) 1) (< (x) 8))", "(and (q) (>= (x) 0))"):
        task, kernels, _ = _lab(goal, ["a12"])
        assert kernels.kernels[0].num.impossible is not None
        assert "divides by zero" in kernels.kernels[0].num.impossible
    # a4 scales y down by z: the kernel requires z ≠ 0 (1 / z defined), whether or not a later step needs y
    for goal in ("(and (p) (= (y) 4))", "(and)"):
        task, kernels, state = _lab(goal, ["a4"], y=4.0, z=0.0)
        assert kernels.kernels[0].num.defined_exprs
        assert (
            classify(kernels, state, 0) is Status.PARTIALLY_VALID is predict(task, kernels.plan, state).status
        )


# ---------------------------------------------------------------- delete effects (Alg. 6 done right)


def test_an_atom_needed_later_and_deleted_cannot_come_from_the_state_before() -> None:
    # a1 deletes p; a later a1 needs p; no state before the first a1 can supply it
    task, kernels, _ = _lab("(and)", ["a1", "a1"])
    assert (
        kernels.kernels[0].prop.impossible is not None and "deletes (p)" in kernels.kernels[0].prop.impossible
    )
    state = State(frozenset(task.atom_ids[a] for a in ("(p)", "(q)")), task.init.values)
    assert classify(kernels, state, 0) is Status.INVALID is predict(task, kernels.plan, state).status
    # Alg. 6 as printed, (K ∖ add) ∪ pre, would accept this state
    alg6 = (kernels.kernels[1].prop.pos - kernels.plan[0].action.add) | kernels.plan[0].action.pre_pos
    assert alg6 <= state.atoms


def test_add_and_delete_of_one_atom_keeps_it_true() -> None:
    # a9 adds and deletes r (deletes apply first), and needs r false before: afterwards r holds
    task, kernels, _ = _lab("(and (not (r)) (> (w) 1) (< (x) 8))", ["a9"])
    assert kernels.kernels[0].prop.impossible is not None and "adds (r)" in kernels.kernels[0].prop.impossible
    task, kernels, _ = _lab("(and (<= (* (x) (y)) 6) (r))", ["a9"])
    assert kernels.kernels[0].prop == PropKernel(frozenset(), frozenset({task.atom_ids["(r)"]}))


def test_toy_stay_deletes_and_adds_back() -> None:
    from toy import toy_plan, toy_task

    task = toy_task()
    kernels = compute_kernels(
        task, toy_plan(task, "(stay r1 a)\n(drive r1 a b) @slow\n(drive r1 b c) @slow\n(look r1 c)\n")
    )
    assert kernels.kernels[0].impossible is None
    assert agree_everywhere(task, kernels, task.init)[0] is Status.VALID


# ---------------------------------------------------------------- Prop. 5 on generated-like plans


@cache
def chain(seed: int, sites: int) -> tuple[Task, Plan]:
    return chain_case(seed, sites)


@PROPERTY
@given(seed=st.integers(0, 40), sites=st.integers(2, 12), data=st.data())
def test_prop5_chain_rover_random_plans_and_states(seed: int, sites: int, data: st.DataObject) -> None:
    task, nominal = chain(seed, sites)
    plan = tuple(
        Step(s.action, data.draw(st.sampled_from(s.action.modalities), label=f"modality {k}"))
        for k, s in enumerate(nominal)
    )
    kernels = compute_kernels(task, plan)
    states = trajectory(task, plan)
    agree_everywhere(task, kernels, perturbed(data, task, kernels, states))


# ---------------------------------------------------------------- Prop. 5 on the shipped domains

SHIPPED = {
    "rover": ("fig6-2", "fig6-2", ("scenario1", "scenario2")),
    "zenotravel": ("fig6-7", "fig6-7", ("fig6-8", "fig6-9")),
    "driverlog": ("example", "example", ("example-delay",)),
}


@cache
def shipped(name: str) -> tuple[Task, Plan, tuple[State, ...]]:
    problem, plan_name, state_names = SHIPPED[name]
    folder = domains.root() / name
    domain = load_domain(folder / "domain.pddl")
    task = ground(domain, load_problem(folder / f"{problem}.pddl", domain))
    plan = bind_plan(task, read_plan_file(folder / f"{plan_name}.plan"))
    observed = []
    for s in state_names:
        state = state_from_observation(task, read_observation(folder / f"{s}.json", domain, task.problem))
        assert state is not None
        observed.append(state)
    return task, plan, tuple(observed)


@PROPERTY
@given(name=st.sampled_from(sorted(SHIPPED)), data=st.data())
def test_prop5_shipped_domains_with_any_modalities(name: str, data: st.DataObject) -> None:
    task, nominal, observed = shipped(name)
    plan = tuple(Step(s.action, data.draw(st.sampled_from(s.action.modalities))) for s in nominal)
    kernels = compute_kernels(task, plan)
    states = [*trajectory(task, nominal), *trajectory(task, plan), *observed]
    agree_everywhere(task, kernels, perturbed(data, task, kernels, states))


def test_shipped_scenarios_are_classified_as_the_thesis_says() -> None:
    for name, step, status in (
        ("rover", 1, Status.PARTIALLY_VALID),
        ("zenotravel", 3, Status.PARTIALLY_VALID),
        ("driverlog", 6, Status.PARTIALLY_VALID),
    ):
        task, plan, observed = shipped(name)
        kernels = compute_kernels(task, plan)
        assert classify(kernels, task.init, 0) is Status.VALID
        assert classify(kernels, observed[0], step) is status is predict(task, plan, observed[0], step).status


# ---------------------------------------------------------------- Prop. 5 on the IPC reference plans


def _trajectory_cases() -> list[Path]:
    if not BENCHMARKS.is_dir():
        return []
    return sorted(BENCHMARKS.glob("trajectories/*/pfile*.pddl"))


TRAJECTORIES = _trajectory_cases()


@cache
def ipc(problem: Path) -> tuple[Task, KernelSet, tuple[State, ...]]:
    domain = load_domain(problem.parent / "domain.pddl")
    task = ground(domain, load_problem(problem, domain))
    plan = bind_plan(task, read_plan_file(problem.with_suffix(".solution")))
    return task, compute_kernels(task, plan), tuple(trajectory(task, plan))


@pytest.mark.skipif(not TRAJECTORIES, reason="../shared/benchmarks is not present")
@pytest.mark.parametrize("domain", sorted({p.parent.name for p in TRAJECTORIES}))
def test_ipc_reference_plans_are_valid_by_their_kernels_at_every_step(domain: str) -> None:
    cases = [p for p in TRAJECTORIES if p.parent.name == domain]
    assert len(cases) == 12
    for problem in cases:
        _, kernels, states = ipc(problem)
        for i, state in enumerate(states):
            assert classify(kernels, state, i) is Status.VALID, (problem.name, i)
            assert safe_modalities(kernels, state, i) if i < len(kernels.plan) else True


def _ipc_property(problems: list[Path], examples: int) -> Callable[[], None]:
    @settings(max_examples=examples, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(problem=st.sampled_from(problems), data=st.data())
    def run(problem: Path, data: st.DataObject) -> None:
        task, kernels, states = ipc(problem)
        agree_everywhere(task, kernels, perturbed(data, task, kernels, list(states)))

    return run


@pytest.mark.skipif(not TRAJECTORIES, reason="../shared/benchmarks is not present")
@pytest.mark.parametrize("domain", sorted({p.parent.name for p in TRAJECTORIES}))
def test_prop5_ipc_reference_plans_perturbed_states(domain: str) -> None:
    _ipc_property([p for p in TRAJECTORIES if p.parent.name == domain], 60)()


@pytest.mark.slow
@pytest.mark.skipif(not TRAJECTORIES, reason="../shared/benchmarks is not present")
def test_prop5_ipc_reference_plans_many_states() -> None:
    _ipc_property(TRAJECTORIES, 3000)()


# ---------------------------------------------------------------- safe execution modalities (Def. 18, Alg. 9)


def _check_safe(task: Task, kernels: KernelSet, state: State, step: int) -> None:
    plan = kernels.plan
    safe = {m.name for m in safe_modalities(kernels, state, step)}
    action = plan[step].action
    for m in action.modalities:
        changed = (*plan[:step], Step(action, m), *plan[step + 1 :])
        valid = predict(task, changed, state, step).status is Status.VALID
        # one simulated step, then the rest of the plan from the state it leads to
        stepped = is_applicable(task, state, action, m) and (
            predict(task, plan, apply(state, action, m), step + 1).status is Status.VALID
        )
        assert (m.name in safe) == valid == stepped, (step, m.name, safe)
    # Observation 7: the plan's own modality is safe exactly when the plan is valid at this step
    assert (plan[step].modality.name in safe) == (classify(kernels, state, step) is Status.VALID)


@PROPERTY
@given(seed=st.integers(0, 40), sites=st.integers(2, 10), data=st.data())
def test_safe_modalities_keep_the_plan_valid_and_only_they_do(
    seed: int, sites: int, data: st.DataObject
) -> None:
    task, plan = chain(seed, sites)
    kernels = compute_kernels(task, plan)
    states = trajectory(task, plan)
    state = perturbed(data, task, kernels, states)
    _check_safe(task, kernels, state, data.draw(st.integers(0, len(plan) - 1)))


@PROPERTY
@given(name=st.sampled_from(sorted(SHIPPED)), data=st.data())
def test_safe_modalities_shipped_domains(name: str, data: st.DataObject) -> None:
    task, plan, observed = shipped(name)
    kernels = compute_kernels(task, plan)
    state = perturbed(data, task, kernels, [*trajectory(task, plan), *observed])
    _check_safe(task, kernels, state, data.draw(st.integers(0, len(plan) - 1)))


def test_safe_modalities_of_rover_scenario1() -> None:
    # §6.7.1: after the first drive the power is short; no modality of tp keeps the plan valid unchanged
    task, plan, (scenario1, _) = shipped("rover")
    kernels = compute_kernels(task, plan)
    assert safe_modalities(kernels, scenario1, 1) == ()
    # from the initial state the first drive may go in any modality (agile arrives at time 49 < 50)
    assert [m.name for m in safe_modalities(kernels, task.init, 0)] == ["safe", "cruise", "agile"]
    with pytest.raises(ValueError):
        safe_modalities(kernels, task.init, len(plan))


# ---------------------------------------------------------------- incremental kernels (§8.4.1)


@PROPERTY
@given(seed=st.integers(0, 40), sites=st.integers(2, 12), data=st.data())
def test_reconfigured_kernels_equal_rebuilt_ones(seed: int, sites: int, data: st.DataObject) -> None:
    task, plan = chain(seed, sites)
    kernels = compute_kernels(task, plan)
    new = tuple(
        Step(s.action, data.draw(st.sampled_from(s.action.modalities))) if data.draw(st.booleans()) else s
        for s in plan
    )
    updated = reconfigured(kernels, new)
    assert updated.kernels == compute_kernels(task, new).kernels
    changed = [i for i, (a, b) in enumerate(zip(plan, new, strict=True)) if a.modality is not b.modality]
    last = max(changed, default=-1)
    # only the numeric kernels up to the last changed step are new objects; the rest are shared
    for i, (old, k) in enumerate(zip(kernels.kernels, updated.kernels, strict=True)):
        assert k.prop is old.prop
        assert (k.num is old.num) or i <= last


def test_reconfigured_rejects_another_plan() -> None:
    task, plan = chain(1, 4)
    kernels = compute_kernels(task, plan)
    with pytest.raises(ValueError, match="rebuild"):
        reconfigured(kernels, plan[1:])


@PROPERTY
@given(seed=st.integers(0, 40), sites=st.integers(3, 10), data=st.data())
def test_prepended_kernels_equal_rebuilt_ones(seed: int, sites: int, data: st.DataObject) -> None:
    task, plan = chain(seed, sites)
    kernels = compute_kernels(task, plan)
    start = data.draw(st.integers(0, len(plan)))
    patch = tuple(data.draw(st.lists(st.sampled_from(plan), max_size=3)))
    assert prepend(kernels, patch, start).kernels == compute_kernels(task, patch + plan[start:]).kernels


# ---------------------------------------------------------------- shortcuts by the kernels (triangle tables)


@PROPERTY
@given(seed=st.integers(0, 40), sites=st.integers(2, 10), data=st.data())
def test_shortcut_keeps_the_plan_valid(seed: int, sites: int, data: st.DataObject) -> None:
    task, nominal = chain(seed, sites)
    steps: list[Step] = []
    for s in nominal:  # random modalities, some looks repeated: detours the kernels can drop
        steps.append(Step(s.action, data.draw(st.sampled_from(s.action.modalities))))
        if s.action.schema == "look" and data.draw(st.booleans()):
            steps.append(Step(s.action, data.draw(st.sampled_from(s.action.modalities))))
    plan = tuple(steps)
    kernels = compute_kernels(task, plan)
    values = list(task.init.values)
    values[task.fluent_ids["(power)"]] = 1000.0  # enough power and time for any modalities
    values[task.fluent_ids["(time)"]] = -1000.0
    start = State(task.init.atoms, tuple(values))
    state = start if data.draw(st.booleans(), label="start") else perturbed(data, task, kernels, [start])
    window = data.draw(st.integers(0, 6), label="window")
    if not kernels.kernels[0].holds(state, task.tolerance):
        event("not valid from the state")
        with pytest.raises(ValueError, match="K⁰"):
            shortcut(kernels, state, window=window)
        return
    short = shortcut(kernels, state, window=window)
    kept = [s for i, s in enumerate(plan) if i not in set(short.dropped)]
    assert list(short.plan) == kept and list(short.dropped) == sorted(set(short.dropped))
    assert predict(task, short.plan, state).status is Status.VALID
    assert short.kernels.kernels == compute_kernels(task, short.plan).kernels
    if window == 0:
        assert short.dropped == () and short.plan == plan
    event(f"dropped {min(len(short.dropped), 3)}{'+' if len(short.dropped) >= 3 else ''} steps")


def test_shortcut_drops_a_detour_and_keeps_needed_steps() -> None:
    task, plan, _ = shipped("zenotravel")
    detour = make_plan(task, "(board p2 f1 a1) @normal\n(debark p2 f1 a1) @normal\n")
    longer = detour + plan
    assert predict(task, longer).status is Status.VALID
    short = shortcut(compute_kernels(task, longer), task.init, window=4)
    assert short.dropped == (0, 1) and short.plan == plan
    assert shortcut(compute_kernels(task, plan), task.init).dropped == ()
    with pytest.raises(ValueError, match="window"):
        shortcut(compute_kernels(task, plan), task.init, window=-1)


# ---------------------------------------------------------------- kernel replanning (§8.4.3)


def _zeno_trajectory(problem: str) -> tuple[Task, Plan]:
    folder = BENCHMARKS / "trajectories" / "zenotravel"
    if not folder.is_dir():
        pytest.skip("../shared/benchmarks is not present")
    domain = load_domain(folder / "domain.pddl")
    task = ground(domain, load_problem(folder / f"{problem}.pddl", domain))
    return task, bind_plan(task, read_plan_file(folder / f"{problem}.solution"))


def _low_fuel(task: Task, state: State, factor: float) -> State:
    values = list(state.values)
    for f, name in enumerate(task.fluents):
        if name.startswith("(fuel "):
            values[f] *= factor
    return State(state.atoms, tuple(values))


@pytest.mark.parametrize(("lookahead", "window"), [(0, 0), (4, 0), (4, 8)])
def test_kernel_replanning_patches_a_fuel_shortage(lookahead: int, window: int) -> None:
    task, plan = _zeno_trajectory("pfile7")
    kernels = compute_kernels(task, plan)
    state = _low_fuel(task, trajectory(task, plan)[3], 0.3)
    assert classify(kernels, state, 3) is Status.PARTIALLY_VALID
    result = kernel_replan(
        task,
        plan,
        3,
        state,
        kernels,
        ReplanOptions(timeout_s=20, scratch_timeout_s=0, lookahead=lookahead, shortcut_window=window),
    )
    assert result.status is RepairStatus.PATCHED and result.kernel is not None
    assert [s.action.schema for s in result.patch] == ["refuel"]
    repaired = result.patch + plan[result.kernel :]
    assert result.plan == tuple(s for i, s in enumerate(repaired) if i not in result.dropped)
    assert window or not result.dropped
    assert predict(task, result.plan, state).status is Status.VALID
    assert result.kernels is not None and result.kernels.kernels == compute_kernels(task, result.plan).kernels
    if lookahead:
        estimates = [a.estimate for a in result.attempts if a.status != "dead-end"]
        assert estimates == sorted(estimates)


def test_kernel_goal_is_the_kernel() -> None:
    task, plan = _zeno_trajectory("pfile7")
    kernels = compute_kernels(task, plan)
    state = _low_fuel(task, trajectory(task, plan)[3], 0.3)
    goal = kernel_goal(task, kernels.kernels[3], state)
    assert goal.pos == kernels.kernels[3].prop.pos and len(goal.numeric) == len(
        kernels.kernels[3].num.comparisons
    )
    undefined = State(state.atoms, (math.nan, *state.values[1:]))
    assert len(kernel_goal(task, kernels.kernels[3], undefined).numeric) == len(goal.numeric) + 1


def test_kernel_replanning_on_fig6_9_and_already_valid() -> None:
    task, plan, (_, fig6_9) = shipped("zenotravel")
    kernels = compute_kernels(task, plan)
    result = kernel_replan(task, plan, 3, fig6_9, kernels, ReplanOptions(timeout_s=20, scratch_timeout_s=0))
    assert result.status is RepairStatus.PATCHED and predict(task, result.plan, fig6_9).status is Status.VALID
    nominal = trajectory(task, plan)[3]
    same = kernel_replan(task, plan, 3, nominal, kernels)
    assert same.status is RepairStatus.ALREADY_VALID and same.plan == plan[3:] and same.attempts == ()


def _late_chain() -> tuple[Task, Plan, State]:
    """A chain rover driving safe (slow), late by an amount that only faster drives can make up."""
    for seed in range(100):
        task, plan = chain(seed, 5)
        slow = tuple(Step(s.action, s.action.modalities[0]) for s in plan)  # safe / lr
        fast = tuple(
            Step(s.action, s.action.modalities[-1] if s.action.schema == "drive" else s.action.modalities[0])
            for s in plan
        )
        time = task.fluent_ids["(time)"]
        t_slow = predict(task, slow).final_state.values[time]
        t_fast = predict(task, fast).final_state.values[time]
        if predict(task, fast).status is Status.VALID and t_slow > t_fast + 2:
            limit = next(c for c in task.goal.numeric if "time" in c.text)
            slack = -limit.expr.evaluate(predict(task, fast).final_state.values)  # limit - t_fast
            values = list(task.init.values)
            values[time] += slack / 2
            return task, slow, State(task.init.atoms, tuple(values))
    raise AssertionError("no suitable chain rover")


def test_kernel_replanning_falls_back_to_scratch_when_no_kernel_can_be_reached() -> None:
    # time only grows: no patch can bring the late rover back into K^0, but driving agile meets the goal
    task, slow, state = _late_chain()
    kernels = compute_kernels(task, slow)
    assert classify(kernels, state, 0) is Status.PARTIALLY_VALID
    result = kernel_replan(task, slow, 0, state, kernels, ReplanOptions(timeout_s=5, scratch_timeout_s=20))
    assert result.status is RepairStatus.REPLANNED and result.kernel is None
    assert [a.kernel for a in result.attempts] == [0, None] and result.attempts[0].status != "solved"
    assert predict(task, result.plan, state).status is Status.VALID
    none = kernel_replan(task, slow, 0, state, kernels, ReplanOptions(timeout_s=5, scratch_timeout_s=0))
    assert none.status is RepairStatus.FAILED and none.plan == ()


def test_kernel_replanning_lookahead_skips_ahead() -> None:
    # with lookahead a patch may replace the first slow drive by a fast one and join a later kernel
    task, slow, state = _late_chain()
    kernels = compute_kernels(task, slow)
    result = kernel_replan(
        task, slow, 0, state, kernels, ReplanOptions(timeout_s=20, scratch_timeout_s=0, lookahead=len(slow))
    )
    if result.status is RepairStatus.PATCHED:
        assert result.kernel is not None and result.kernel > 0
        assert predict(task, result.plan, state).status is Status.VALID
    else:
        assert result.status is RepairStatus.FAILED
    assert all(a.kernel is not None and 0 <= a.kernel < len(slow) for a in result.attempts)


def test_replan_from_scratch_is_checked() -> None:
    task, plan, (_, fig6_9) = shipped("zenotravel")
    result = replan_from_scratch(task, fig6_9, timeout_s=30)
    assert result.status is RepairStatus.REPLANNED
    assert predict(task, result.plan, fig6_9).status is Status.VALID
    with pytest.raises(ValueError):
        kernel_replan(task, plan, 3, fig6_9, compute_kernels(task, plan[1:]))


# ---------------------------------------------------------------- the command


@pytest.fixture
def kernel_cli() -> Callable[..., tuple[int, str, str]]:
    """``flexrr kernel ...`` (registered in ``flexrr.cli.main.COMMANDS``)."""
    assert "kernel" in cli.COMMANDS
    return run_cli


def test_cli_prints_every_kernel(kernel_cli: Callable[..., tuple[int, str, str]]) -> None:
    code, out, _ = kernel_cli("kernel", "rover", "fig6-2", "fig6-2")
    assert code == 0
    assert out.count("K^") == 6 and "K^5  the goal" in out
    assert "(power r1) > 300" in out and "(in r1 a)" in out


def test_cli_checks_a_state(kernel_cli: Callable[..., tuple[int, str, str]]) -> None:
    code, out, _ = kernel_cli("kernel", "rover", "fig6-2", "fig6-2", "--state", "scenario1", "--step", "1")
    assert code == 1
    assert "does not satisfy K^1" in out and "partially-valid" in out
    assert "fails: (power r1) - 6.5*(memoryc r1) > 774  (now 764; from the goal: (> (power r1) 300))" in out
    assert "safe modalities of step 1 (tp r1 b): none" in out
    code, out, _ = kernel_cli("kernel", "zenotravel", "fig6-7", "fig6-7", "--state", "fig6-9", "--step", "4")
    assert code == 1 and "does not satisfy K^4" in out


def test_cli_json(kernel_cli: Callable[..., tuple[int, str, str]], tmp_path: Path) -> None:
    task, plan, _ = shipped("rover")
    nominal = trajectory(task, plan)[2]
    state_file = tmp_path / "nominal.json"
    from flexrr.task.stateio import state_to_json

    state_file.write_text(json.dumps(state_to_json(task, nominal)))
    folder = domains.root() / "rover"
    args = ("kernel", str(folder / "domain.pddl"), str(folder / "fig6-2.pddl"), str(folder / "fig6-2.plan"))
    code, out, err = kernel_cli(*args, "--state", str(state_file), "--step", "2", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert len(doc["kernels"]) == 6 and doc["kernels"][5]["before"] is None
    assert doc["check"]["satisfied"] and doc["check"]["status"] == "valid"
    drive = plan[2].action
    expected = [
        m.name
        for m in drive.modalities
        if predict(task, (*plan[:2], Step(drive, m), *plan[3:]), nominal, 2).status is Status.VALID
    ]
    assert "cruise" in expected and doc["check"]["safe_modalities"] == expected
    assert {c["comparison"] for c in doc["kernels"][5]["numeric"]} == {
        "(power r1) > 300",
        "(time) < 50",
        "(memory r1) = 4",
    }
    code, out, _ = kernel_cli(*args, "--json")
    assert code == 0 and "check" not in json.loads(out)


@pytest.mark.parametrize(
    "extra",
    [
        ("--step", "1"),
        ("--state", "scenario1", "--step", "9"),
        ("--state", "nosuchfile.json"),
        ("--tolerance", "-1"),
    ],
)
def test_cli_bad_input(kernel_cli: Callable[..., tuple[int, str, str]], extra: tuple[str, ...]) -> None:
    code, _, err = kernel_cli("kernel", "rover", "fig6-2", "fig6-2", *extra)
    assert code == 2 and err


def test_cli_bad_plan_is_located(kernel_cli: Callable[..., tuple[int, str, str]], tmp_path: Path) -> None:
    bad = tmp_path / "bad.plan"
    bad.write_text("(drive r1 a b) @cruise\n(fly r1)\n")
    code, _, err = kernel_cli("kernel", "rover", "fig6-2", str(bad))
    assert code == 2 and f"{bad}:2:" in err


# ---------------------------------------------------------------- helpers used above are exercised


def test_perturbations_reach_all_three_statuses() -> None:
    """The state generator is not trivial: near-bound states give all three statuses on the chain rover."""
    task, plan = chain(5, 8)
    kernels = compute_kernels(task, plan)
    rng = random.Random(0)
    seen: set[Status] = set()
    states = trajectory(task, plan)
    for _ in range(300):
        state = states[rng.randrange(len(states))]
        values = list(state.values)
        values[rng.randrange(len(values))] *= rng.choice(FACTORS)
        atoms = set(state.atoms) ^ ({rng.randrange(len(task.atoms))} if rng.random() < 0.2 else set())
        seen.update(agree_everywhere(task, kernels, State(frozenset(atoms), tuple(values))))
    assert seen == set(Status)


# ---------------------------------------------------------------- the hard ZenoTravel of §8.5 (bench data)


def test_hard_zenotravel_refuels_only_at_stations() -> None:
    from flexrr import benchmarks as shipped
    from flexrr.experiment.kernel_cases import kernel_task

    normal, _ = kernel_task("normal", 3, shipped.root())
    hard, _ = kernel_task("hard", 3, shipped.root())
    stations = {a for a in hard.static_atoms if a.startswith("(station ")}
    cities = {o for o, t in hard.problem.objects if t == "city"}
    starts = {a.split()[2].rstrip(")") for a in hard.atom_names(hard.init) if a.startswith("(at plane")}
    assert stations == {f"(station {c})" for c in cities if int(c[4:]) % 2 == 0 or c in starts}
    assert len(stations) < len(cities)
    refuel_normal = [a for a in normal.actions if a.schema == "refuel"]
    refuel_hard = [a for a in hard.actions if a.schema == "refuel"]
    assert refuel_hard and len(refuel_hard) < len(refuel_normal)
    assert all(f"(station {a.args[1]})" in stations for a in refuel_hard)
