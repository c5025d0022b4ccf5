"""PDDL 2.1 level-2 through Unified Planning: or/implies/iff/exists/forall and conditional/forall effects.

UP problems built with ``unified_planning.shortcuts`` are solved by the
``flexrr`` OneshotPlanner and every plan is checked by UP's own
``sequential_plan_validator``, the independent check; UP's test cases that
use these constructs run through the planner and the validator; flexrr's
verdict on random plans is UP's; the conversion back to UP writes the same
constructs (the ADL corpus of ``tests/data/adl`` round-trips and its plans
are valid by UP's validator); ``flexrr-repair`` (ReCon) refuses them with
the reason.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("unified_planning")

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from unified_planning.engines.results import (
    FailedValidationReason,
    PlanGenerationResultStatus,
    ValidationResultStatus,
)
from unified_planning.io import PDDLReader
from unified_planning.plans import ActionInstance, SequentialPlan
from unified_planning.shortcuts import (
    And,
    BoolType,
    Equals,
    Exists,
    Fluent,
    Forall,
    Iff,
    Implies,
    InstantaneousAction,
    IntType,
    Not,
    Object,
    OneshotPlanner,
    Or,
    PlanRepairer,
    PlanValidator,
    Problem,
    RealType,
    UserType,
    Variable,
)

import flexrr
import flexrr.up
from conftest import ROOT
from flexrr.lang.load import domain_from_text, problem_from_text
from flexrr.plan.planner import PlanStatus, plan
from flexrr.up import kind, suite
from flexrr.up.convert import Unsupported, from_up, regroup, steps_to_up, to_up
from test_up import _same_task

ADL = {feature for _, feature in kind.ADL}


def _reference(problem: Any, up_plan: Any) -> ValidationResultStatus:
    with PlanValidator(name="sequential_plan_validator") as validator:
        return validator.validate(problem, up_plan).status  # type: ignore[no-any-return]


def _flexrr_verdict(problem: Any, up_plan: Any) -> ValidationResultStatus:
    with PlanValidator(name="flexrr") as validator:
        return validator.validate(problem, up_plan).status  # type: ignore[no-any-return]


def _solve(problem: Any) -> Any:
    with OneshotPlanner(name="flexrr") as planner:
        assert planner.supports(problem.kind)
        result = planner.solve(problem, timeout=20)
    assert result.status is PlanGenerationResultStatus.SOLVED_SATISFICING, result.log_messages
    return result.plan


# ------------------------------------------------------------------ problems built with UP's shortcuts


def _carry() -> Any:
    """A robot carries every ball of its room along (forall + when effects); a room with a ball can be lit.

    The robot may only enter an unlit room from another room (an ``or`` with
    an object inequality); the goal says every ball is in ``r2`` and, with an
    implication under a ``forall``, that ``r2`` is lit if a ball is there.
    The move counter is a bounded int (at most 10 moves).
    """
    room, ball = UserType("Room"), UserType("Ball")
    at = Fluent("at", BoolType(), b=ball, r=room)
    robot, lit = Fluent("robot", BoolType(), r=room), Fluent("lit", BoolType(), r=room)
    moves = Fluent("moves", IntType(0, 10))
    move = InstantaneousAction("move", a=room, b=room)
    a, b = move.parameters
    x = Variable("x", ball)
    move.add_precondition(robot(a))
    move.add_precondition(Or(lit(b), Not(Equals(a, b))))
    move.add_effect(robot(a), False)
    move.add_effect(robot(b), True)
    move.add_increase_effect(moves, 1)
    move.add_effect(at(x, a), False, at(x, a), [x])
    move.add_effect(at(x, b), True, at(x, a), [x])
    switch = InstantaneousAction("switch", r=room)
    (r,) = switch.parameters
    switch.add_precondition(robot(r))
    switch.add_precondition(Exists(at(x, r), x))
    switch.add_effect(lit(r), True)
    problem = Problem("carry")
    for f in (at, robot, lit):
        problem.add_fluent(f, default_initial_value=False)
    problem.add_fluent(moves, default_initial_value=0)
    problem.add_actions([move, switch])
    rooms = [Object(f"r{i}", room) for i in range(3)]
    balls = [Object(f"b{i}", ball) for i in range(2)]
    problem.add_objects([*rooms, *balls])
    problem.set_initial_value(robot(rooms[0]), True)
    problem.set_initial_value(at(balls[0], rooms[0]), True)
    problem.set_initial_value(at(balls[1], rooms[1]), True)
    problem.add_goal(Forall(at(x, rooms[2]), x))
    problem.add_goal(Forall(Implies(at(x, rooms[2]), lit(rooms[2])), x))
    return problem


def _lamps(cost: float = 1.0) -> Any:
    """Lamps toggled by conditional effects (turning one on costs ``cost`` power), heated only when on xor hot.

    ``toggle`` needs ``power != 0`` (a negated numeric equality: a
    disjunction), ``heat`` an ``iff``; the goal is a disjunction of
    conjunctions. The power (2 at first) is bounded below by 0 and only a
    conditional effect decreases it: the bound holds only when that effect fires.
    """
    lamp = UserType("Lamp")
    on, hot = Fluent("on", BoolType(), l=lamp), Fluent("hot", BoolType(), l=lamp)
    power = Fluent("power", RealType(0, 10))
    toggle = InstantaneousAction("toggle", l=lamp)
    (lt,) = toggle.parameters
    toggle.add_precondition(Not(Equals(power, 0)))
    toggle.add_effect(on(lt), False, on(lt))
    toggle.add_effect(on(lt), True, Not(on(lt)))
    toggle.add_decrease_effect(power, cost, Not(on(lt)))
    heat = InstantaneousAction("heat", l=lamp)
    (lh,) = heat.parameters
    heat.add_precondition(Iff(on(lh), Not(hot(lh))))
    heat.add_effect(hot(lh), True)
    problem = Problem("lamps")
    problem.add_fluent(on, default_initial_value=False)
    problem.add_fluent(hot, default_initial_value=False)
    problem.add_fluent(power, default_initial_value=2)
    problem.add_actions([toggle, heat])
    lamps = [Object(f"l{i}", lamp) for i in range(2)]
    problem.add_objects(lamps)
    problem.add_goal(
        Or(And(hot(lamps[0]), Not(on(lamps[0])), Not(on(lamps[1]))), And(hot(lamps[1]), power > 5))
    )
    return problem


def _tower() -> Any:
    """Blocks: ``clear`` needs no block on ``x`` where the quantified variable is named ``x`` too."""
    block = UserType("Block")
    above = Fluent("above", BoolType(), a=block, b=block)
    done = Fluent("done", BoolType(), b=block)
    take = InstantaneousAction("take", x=block, y=block)
    x, y = take.parameters
    take.add_precondition(above(x, y))
    take.add_precondition(Forall(Not(above(Variable("x", block), x)), Variable("x", block)))
    take.add_effect(above(x, y), False)
    finish = InstantaneousAction("finish", x=block)
    (fx,) = finish.parameters
    finish.add_precondition(Forall(Not(above(fx, Variable("x", block))), Variable("x", block)))
    finish.add_effect(done(fx), True)
    problem = Problem("tower")
    problem.add_fluent(above, default_initial_value=False)
    problem.add_fluent(done, default_initial_value=False)
    problem.add_actions([take, finish])
    blocks = [Object(f"k{i}", block) for i in range(3)]
    problem.add_objects(blocks)
    problem.set_initial_value(above(blocks[2], blocks[1]), True)
    problem.set_initial_value(above(blocks[1], blocks[0]), True)
    problem.add_goal(done(blocks[0]))
    return problem


def _sum() -> Any:
    """One step adds 1 for every object with ``p`` (forall + when on a numeric effect): UP sums them."""
    thing = UserType("T")
    p, c = Fluent("p", BoolType(), x=thing), Fluent("c", RealType())
    count = InstantaneousAction("count")
    x = Variable("x", thing)
    count.add_increase_effect(c, 1, p(x), [x])
    problem = Problem("sum")
    problem.add_fluent(p, default_initial_value=False)
    problem.add_fluent(c, default_initial_value=0)
    problem.add_action(count)
    objects = [Object(f"o{i}", thing) for i in range(3)]
    problem.add_objects(objects)
    problem.set_initial_value(p(objects[0]), True)
    problem.set_initial_value(p(objects[2]), True)
    problem.add_goal(Equals(c, 4))
    return problem


BUILT = {"carry": _carry, "lamps": _lamps, "lamps-1.5": lambda: _lamps(1.5), "sum": _sum, "tower": _tower}


@pytest.mark.parametrize("name", sorted(BUILT))
def test_built_problems_are_solved_with_plans_ups_validator_accepts(name: str) -> None:
    problem = BUILT[name]()
    assert set(problem.kind.features) & ADL
    found = _solve(problem)
    assert found.actions
    assert _reference(problem, found) is ValidationResultStatus.VALID
    assert _flexrr_verdict(problem, found) is ValidationResultStatus.VALID


def test_the_constructs_land_where_the_model_keeps_them() -> None:
    converted = from_up(_carry())
    move = converted.domain.action("move")
    assert move is not None and len(move.formulas) == 1 and len(move.conditional) == 1
    (carry,) = move.conditional  # the two forall/when effects of one condition: one conditional effect
    assert [p.name for p in carry.parameters] == ["?x"] and carry.add and carry.delete
    assert len(converted.problem.goal_formulas) == 2 and not converted.problem.goal
    take = from_up(_tower()).domain.action("take")
    assert take is not None
    (forall,) = take.formulas  # UP's variable x next to the parameter x: renamed, not captured
    assert type(forall).__name__ == "Quantified" and forall.parameters[0].name == "?x_1"


def test_a_bounded_fluent_changed_by_a_conditional_effect_is_bounded_only_when_it_fires() -> None:
    problem = _lamps(1.5)
    toggle, heat = problem.action("toggle"), problem.action("heat")
    l0, l1 = problem.object("l0"), problem.object("l1")
    ok = SequentialPlan([ActionInstance(a, (l0,)) for a in (toggle, heat, toggle)])  # power 2 → 0.5 → 0.5
    over = SequentialPlan([ActionInstance(toggle, (lamp,)) for lamp in (l0, l1)])  # 2 → 0.5 → -1 < 0
    for plan_, want in ((ok, ValidationResultStatus.VALID), (over, ValidationResultStatus.INVALID)):
        assert _reference(problem, plan_) is want
        assert _flexrr_verdict(problem, plan_) is want


def test_a_negated_numeric_equality_is_a_disjunction() -> None:
    problem = _lamps(1.0)
    toggle, heat = problem.action("toggle"), problem.action("heat")
    l0, l1 = problem.object("l0"), problem.object("l1")
    # power 2 → 1 → 0; heat l0; toggling l1 off then needs power != 0; the goal would hold after
    steps = [(toggle, l0), (toggle, l1), (heat, l0), (toggle, l1), (toggle, l0)]
    plan_ = SequentialPlan([ActionInstance(a, (o,)) for a, o in steps])
    assert _reference(problem, plan_) is ValidationResultStatus.INVALID
    with PlanValidator(name="flexrr") as validator:
        verdict = validator.validate(problem, plan_)
    text = verdict.log_messages[0].message if verdict.log_messages else ""
    assert verdict.status is ValidationResultStatus.INVALID
    assert "step 4" in text and "(or (< (power) 0) (> (power) 0))" in text, text
    shorter = SequentialPlan([*plan_.actions[:3], ActionInstance(toggle, (l0,))])  # l1 stays on
    assert _reference(problem, shorter) is _flexrr_verdict(problem, shorter) is ValidationResultStatus.INVALID


def _groundings(problem: Any) -> list[ActionInstance]:
    out = []
    for action in problem.actions:
        domains = [list(problem.objects(p.type)) for p in action.parameters]
        out.extend(ActionInstance(action, combo) for combo in itertools.product(*domains))
    return out


def _walk(problem: Any, picks: list[int]) -> SequentialPlan:
    """Steps UP's validator finds applicable, one after the other, chosen by ``picks``.

    (UP 1.3's SequentialSimulator cannot say: ``is_applicable`` fails an
    assertion on a bounded fluent whose conditional effect does not fire.)
    """
    options = _groundings(problem)
    steps: list[ActionInstance] = []
    with PlanValidator(name="sequential_plan_validator") as validator:
        for k in picks:
            for shift in range(len(options)):
                candidate = options[(k + shift) % len(options)]
                result = validator.validate(problem, SequentialPlan([*steps, candidate]))
                if result.reason is not FailedValidationReason.INAPPLICABLE_ACTION:
                    steps.append(candidate)
                    break
            else:
                break
    return SequentialPlan(steps)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(sorted(BUILT)),
    walk=st.booleans(),
    picks=st.lists(st.integers(0, 10**6), max_size=6),
)
def test_flexrr_and_ups_validator_agree_on_random_plans(name: str, walk: bool, picks: list[int]) -> None:
    """Random steps (mostly inapplicable ones) or random walks of applicable steps (the goal decides)."""
    problem = BUILT[name]()
    if walk:
        plan_ = _walk(problem, picks)
    else:
        options = _groundings(problem)
        plan_ = SequentialPlan([options[k % len(options)] for k in picks])
    assert _flexrr_verdict(problem, plan_) is _reference(problem, plan_)


def test_a_universal_conditional_increase_adds_once_per_object() -> None:
    problem = _sum()
    found = _solve(problem)
    assert len(found.actions) == 2  # 2 objects with p: +2 a step, 4 wanted
    assert _reference(problem, found) is ValidationResultStatus.VALID


# ------------------------------------------------------------------ UP's own test cases


@pytest.fixture(scope="module")
def adl_cases() -> list[suite.Case]:
    """UP's cases with disjunctions, quantifiers or conditional effects and nothing else flexrr lacks."""
    cases, _ = suite.load_cases()
    return [
        c
        for c in cases
        if set(c.problem.kind.features) & ADL and not kind.unsupported_features(c.problem.kind)
    ]


def test_ups_adl_cases_are_solved_with_valid_plans(adl_cases: list[suite.Case]) -> None:
    assert len(adl_cases) >= 20  # 21 in UP 1.3: basic_exists, safe_road, conditional_effect, ...
    outcomes = suite.run(adl_cases, "flexrr", "oneshot", timeout=5.0)
    assert len(outcomes) == len(adl_cases)  # none routed away
    errors = [f"{o.case}: {o.status} {o.error}" for o in outcomes if o.error]
    assert not errors, "\n".join(errors)
    solvable = {c.name for c in adl_cases if c.solvable}
    assert all(o.solved and o.valid is True for o in outcomes if o.case in solvable)


def test_ups_adl_cases_get_ups_verdicts(adl_cases: list[suite.Case]) -> None:
    outcomes = suite.run(adl_cases, "flexrr", "validation")
    assert len(outcomes) >= 40 and all(o.supported for o in outcomes)
    disagree = [f"{o.case}: {o.status} {o.error}" for o in outcomes if o.valid is not True]
    assert not disagree, "\n".join(disagree)


def test_hidden_disjunctions_are_solved_validated_and_repaired() -> None:
    """``x != 10`` and an ``iff`` show no ADL feature in UP's kind; every engine takes them now."""
    cases, _ = suite.load_cases()
    hidden = [
        c
        for c in cases
        if c.name.endswith((":negative_linear_conditions", "simple_non_linear_LE_Negative_conditions"))
        or c.name == "examples:counter"
    ]
    assert len(hidden) == 3
    for mode, engine in (("oneshot", "flexrr"), ("validation", "flexrr"), ("repair", "flexrr-repair")):
        outcomes = suite.run(hidden, engine, mode, timeout=5.0)
        assert outcomes and all(o.supported and not o.error for o in outcomes), outcomes
        assert all(o.valid is True for o in outcomes if mode == "validation" or o.solved)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_verdicts_on_random_plans_of_ups_adl_cases_are_ups(adl_cases: list[suite.Case], data: Any) -> None:
    case = data.draw(st.sampled_from(adl_cases), label="case")
    options = _groundings(case.problem)
    picks = data.draw(st.lists(st.integers(0, len(options) - 1), max_size=6), label="steps")
    plan_ = SequentialPlan([options[k] for k in picks])
    assert _flexrr_verdict(case.problem, plan_) is _reference(case.problem, plan_)


def test_the_repairer_declares_and_says_what_recon_cannot_take(adl_cases: list[suite.Case]) -> None:
    assert suite.run(adl_cases, "flexrr-repair", "repair") == []  # routed away by kind
    problem = _carry()
    with PlanRepairer(name="flexrr-repair") as repairer:
        assert not repairer.supports(problem.kind)
        repairer.skip_checks = True
        result = repairer.repair(problem, SequentialPlan([]))
    assert result.status is PlanGenerationResultStatus.UNSUPPORTED_PROBLEM
    text = result.log_messages[0].message if result.log_messages else ""
    assert "CONDITIONAL_EFFECTS" in text and "ReCon" in text, text


# ------------------------------------------------------------------ flexrr → UP


def _adl_pairs() -> list[tuple[Path, Path]]:
    data = ROOT / "tests" / "data" / "adl"
    pairs = [
        (data / f"{d}-domain.pddl", data / f"{p}.pddl")
        for d, p in (
            ("briefcase", "briefcase-p01"),
            ("briefcase", "briefcase-p02"),
            ("doors", "doors-p01"),
            ("grid", "grid-p01"),
        )
    ]
    for name in ("block-grouping", "hydropower"):  # IPC-2023's domains test_adl.py reads, when present
        domain = ROOT.parent / "ipc2023" / name / "domain.pddl"
        if domain.is_file():
            pairs.append((domain, domain.parent / "instances" / "pfile1.pddl"))
    return pairs


ADL_PAIRS = _adl_pairs()


@pytest.mark.parametrize(
    "domain,problem",
    ADL_PAIRS,
    ids=[p.stem if p.parent.name == "adl" else d.parent.name for d, p in ADL_PAIRS],
)
def test_adl_pddl_round_trips_and_its_plans_are_valid_in_up(domain: Path, problem: Path) -> None:
    loaded = flexrr.load(domain, problem)
    compound = any(a.formulas or a.conditional for a in loaded.domain.actions) or loaded.problem.goal_formulas
    assert compound or domain.parent.name == "hydropower"  # its forall-when effects are commented out
    up_problem, _ = to_up(loaded.domain, loaded.problem)  # flexrr → UP, compound constructs written
    _same_task(loaded.task, from_up(up_problem).task)  # → flexrr: the same task
    _same_task(loaded.task, from_up(PDDLReader().parse_problem(str(domain), str(problem))).task)  # UP's parse
    found = plan(loaded.task, timeout_s=60)
    assert found.status is PlanStatus.SOLVED
    assert _reference(up_problem, steps_to_up(up_problem, found.plan)) is ValidationResultStatus.VALID


def test_what_up_cannot_take_back_is_refused_with_the_construct() -> None:
    dom = domain_from_text(
        """(define (domain d) (:requirements :adl) (:types a b)
          (:predicates (p ?x - object) (q))
          (:action go :parameters () :precondition (exists (?y - (either a b)) (p ?y)) :effect (q)))""",
        "d.pddl",
    )
    prob = problem_from_text("(define (problem x) (:domain d) (:objects o - a) (:init) (:goal (q)))", dom)
    with pytest.raises(Unsupported, match=r"variable \?y has the type \(either a b\)"):
        to_up(dom, prob)


def test_modalities_share_compound_preconditions_or_are_not_grouped() -> None:
    text = """(define (domain d) (:requirements :adl :fluents) (:types t)
      (:predicates (p ?x - t) (q ?x - t)) (:functions (f))
      (:action go_fast :parameters (?x - t) :precondition (or (p ?x) (q ?x)) :effect (increase (f) 2))
      (:action go_slow :parameters (?x - t) :precondition (or (p ?x) (q ?x)) :effect (increase (f) 1))
      (:action go_odd :parameters (?x - t) :precondition (exists (?y - t) (p ?y)) :effect (increase (f) 3)))"""
    dom = domain_from_text(text, "d.pddl")
    grouped = regroup(dom, {"go_fast": ("go", "fast"), "go_slow": ("go", "slow")})
    go = grouped.action("go")
    assert go is not None and [m.name for m in go.modalities] == ["fast", "slow"]
    assert go.formulas == dom.actions[0].formulas  # kept on the MMA, not dropped
    with pytest.raises(Unsupported, match="compound preconditions or conditional effects differ"):
        regroup(dom, {"go_fast": ("go", "fast"), "go_odd": ("go", "odd")})


def test_a_quantifier_over_integers_is_unsupported_with_the_reason() -> None:
    """UP's kind shows nothing flexrr lacks (EXISTENTIAL_CONDITIONS): the converter says it."""
    goal, level = Fluent("goal", BoolType()), Fluent("level", IntType(0, 5))
    n = Variable("n", IntType(0, 3))
    reach = InstantaneousAction("reach")
    reach.add_precondition(Exists(Equals(level, n), n))
    reach.add_effect(goal, True)
    problem = Problem("integers")
    problem.add_fluent(goal, default_initial_value=False)
    problem.add_fluent(level, default_initial_value=2)
    problem.add_action(reach)
    problem.add_goal(goal)
    with OneshotPlanner(name="flexrr") as planner:
        assert planner.supports(problem.kind)
        result = planner.solve(problem, timeout=5)
    assert result.status is PlanGenerationResultStatus.UNSUPPORTED_PROBLEM
    text = result.log_messages[0].message if result.log_messages else ""
    assert "variable n ranges over integer[0, 3]" in text, text
