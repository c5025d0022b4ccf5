"""PDDL 2.1 level-2 conditions: or/imply/exists/forall, conditional effects, namespaces (issue 18, item 2).

The compilation (negation normal form in the checker, quantifiers expanded
and disjunctive normal form at grounding, the planner's conjunctive view) is
checked against a direct interpreter of the lifted formulas
(``tests/adl_reference.py``) on random plans: same verdict, same failing
step, same final state.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adl_reference import Reference, RefStep, reference_predict
from conftest import ROOT, run_cli
from flexrr.errors import InputError
from flexrr.lang.load import domain_from_text, load_domain, load_problem, problem_from_text
from flexrr.lang.write import write_mma_domain, write_problem
from flexrr.plan.planner import PlanStatus, plan
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import Plan, Step
from flexrr.task.task import Task

DATA = ROOT / "tests" / "data" / "adl"
IPC2023 = ROOT.parent / "ipc2023"
OWN = [
    ("briefcase", "briefcase-p01"),
    ("briefcase", "briefcase-p02"),
    ("doors", "doors-p01"),
    ("grid", "grid-p01"),
]


def _pairs() -> list[tuple[Path, Path]]:
    pairs = [(DATA / f"{d}-domain.pddl", DATA / f"{p}.pddl") for d, p in OWN]
    # The IPC-2023 domain with level-2 conditions (or goals), when the dataset is beside the checkout;
    # hydropower's forall/when effects are commented out in the dataset's file, so it has none.
    domain = IPC2023 / "block-grouping" / "domain.pddl"
    if domain.is_file():
        pairs.append((domain, IPC2023 / "block-grouping" / "instances" / "pfile1.pddl"))
    return pairs


PAIRS = _pairs()


@cache
def _loaded(domain: Path, problem: Path) -> tuple[Task, Reference]:
    dom = load_domain(domain)
    prob = load_problem(problem, dom)
    task = ground(dom, prob)
    return task, Reference(dom, prob, task.tolerance)


def _ref_step(step: Step) -> RefStep:
    return RefStep(step.action.schema, step.action.args, step.modality.name)


@st.composite
def _plans(draw: st.DrawFn, task: Task, ref: Reference) -> Plan:
    """Random plans, mostly of steps the reference finds applicable, so that they get somewhere."""
    steps: list[Step] = []
    state = ref.init()
    for _ in range(draw(st.integers(0, 12))):
        pool = [
            Step(a, mod)
            for a in task.actions
            for mod in a.modalities
            if ref.precondition(_ref_step(Step(a, mod)), state, relax=True)
        ]
        if not pool or draw(st.integers(0, 4)) == 0:
            pool = [Step(a, mod) for a in task.actions for mod in a.modalities]
        step = pool[draw(st.integers(0, len(pool) - 1))]
        steps.append(step)
        state = ref.apply(_ref_step(step), state)
    return tuple(steps)


@pytest.mark.parametrize("domain,problem", PAIRS, ids=[f"{d.parent.name}/{p.stem}" for d, p in PAIRS])
@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)
@given(data=st.data())
def test_the_predictor_agrees_with_a_direct_evaluation(
    domain: Path, problem: Path, data: st.DataObject
) -> None:
    task, ref = _loaded(domain, problem)
    steps = data.draw(_plans(task, ref))
    prediction = predict(task, steps)
    status, where, final = reference_predict(ref, [_ref_step(s) for s in steps])
    assert prediction.status.value == status
    assert (prediction.failure.step if prediction.failure else None) == where
    if status == "invalid":  # the predictor stops at an invalid step: the states agree up to there
        return
    assert set(task.atom_names(prediction.final_state)) == final.atoms
    for name, value in task.fluent_values(prediction.final_state).items():
        expected = final.values.get(name, math.nan)
        assert (value is None and math.isnan(expected)) or value == pytest.approx(expected)


def test_the_corpus_has_every_construct() -> None:
    """The own domains exercise or, imply, exists, forall (conditions and effects), when, ≠ and goals."""
    kinds: set[str] = set()
    for domain, problem in PAIRS[: len(OWN)]:
        task, _ = _loaded(domain, problem)
        texts = [c.text for a in task.actions for c in a.clauses] + [c.text for c in task.goal.clauses]
        kinds |= {w for w in ("or", "exists", "forall") if any(f"({w} " in t for t in texts)}
        if any(a.conditional for a in task.actions):
            kinds.add("when")
    assert kinds == {"or", "exists", "forall", "when"}


@pytest.mark.parametrize("domain,problem", OWN)
def test_the_planner_solves_the_own_problems_with_valid_plans(domain: str, problem: str) -> None:
    task, _ = _loaded(DATA / f"{domain}-domain.pddl", DATA / f"{problem}.pddl")
    result = plan(task, timeout_s=30)
    assert result.status is PlanStatus.SOLVED
    assert all(step.action is task.action_index[step.action.name] for step in result.plan)
    assert predict(task, result.plan).status is Status.VALID


def test_block_grouping_p01_is_planned_and_validated() -> None:
    domain = IPC2023 / "block-grouping" / "domain.pddl"
    if not domain.is_file():
        pytest.skip("../ipc2023 (the IPC-2023 numeric dataset) is not present")
    task, _ = _loaded(domain, domain.parent / "instances" / "pfile1.pddl")
    result = plan(task, timeout_s=30)
    assert result.status is PlanStatus.SOLVED
    assert predict(task, result.plan).status is Status.VALID


def test_the_cli_plans_and_validates_a_disjunctive_goal(tmp_path: Path) -> None:
    out = tmp_path / "grid.plan"
    domain, problem = str(DATA / "grid-domain.pddl"), str(DATA / "grid-p01.pddl")
    code, _, err = run_cli("plan", domain, problem, "--quiet", "-o", str(out))
    assert code == 0, err
    assert "goal-clause" not in out.read_text()
    code, text, _ = run_cli("validate", domain, problem, str(out))
    assert code == 0 and "Plan is valid" in text


_DOMAIN = """(define (domain d) (:requirements :adl :fluents) (:types t)
  (:predicates (p ?x - t) (q ?x - t) (has-r ?x - t)) (:functions (f) (has-r ?x - t))
  (:action a :parameters (?x - t) :precondition PRE :effect EFF))"""


def _domain(pre: str = "(p ?x)", eff: str = "(q ?x)") -> str:
    return _DOMAIN.replace("PRE", pre).replace("EFF", eff)


def test_a_predicate_and_a_function_of_one_name_are_apart_with_a_warning() -> None:
    dom = domain_from_text(_domain(), "d.pddl")
    assert any(
        "function 'has-r' has the name of a predicate" in w and w.startswith("d.pddl:2:")
        for w in dom.warnings
    )
    prob = problem_from_text(
        "(define (problem x) (:domain d) (:objects o - t) (:init (has-r o) (= (has-r o) 2) (= (f) 1)"
        " (= (gone) 3)) (:goal (q o)))",
        dom,
        "p.pddl",
    )
    assert [w for w in prob.warnings if "declares no function 'gone'" in w]
    task = ground(dom, prob)
    assert "(has-r o)" in task.static_atoms and task.static_values["(has-r o)"] == 2


def test_a_negated_conjunction_and_a_numeric_inequality_become_disjunctions() -> None:
    dom = domain_from_text(_domain("(and (p ?x) (not (and (q ?x) (= (f) 1))))"), "d.pddl")
    (formula,) = dom.actions[0].formulas
    assert type(formula).__name__ == "Or" and len(formula.items) == 3  # (not q) or f < 1 or f > 1


def test_the_domain_writer_keeps_compound_conditions_and_conditional_effects() -> None:
    text = _domain("(or (p ?x) (exists (?y - t) (q ?y)))", "(forall (?y - t) (when (p ?y) (not (q ?y))))")
    dom = domain_from_text(text, "d.pddl")
    again = domain_from_text(write_mma_domain(dom), "w.pddl")
    assert again.actions == dom.actions
    prob = problem_from_text(
        "(define (problem x) (:domain d) (:objects o - t) (:init) (:goal (or (q o) (p o))))", dom
    )
    assert problem_from_text(write_problem(prob), dom).goal_formulas == prob.goal_formulas


@pytest.mark.parametrize(
    "pre,eff,message",
    [
        ("(p ?x)", "(and (safe: (when (p ?x) (increase (f) 1))))", "inside modality"),
        ("(forall (?x - t) (p ?x))", "(q ?x)", "already bound"),
    ],
)
def test_bad_compound_constructs_are_located_errors(pre: str, eff: str, message: str) -> None:
    text = (
        _domain(pre, eff).replace(":effect", ":modalities (safe) :effect")
        if "safe:" in eff
        else _domain(pre, eff)
    )
    with pytest.raises(InputError, match=message):
        domain_from_text(text, "d.pddl")


def test_an_exploding_disjunction_is_refused_with_its_location(monkeypatch: pytest.MonkeyPatch) -> None:
    from flexrr.task import ground as ground_module

    monkeypatch.setattr(ground_module, "MAX_ALTERNATIVES", 8)
    dom = domain_from_text(_domain("(forall (?y - t) (or (p ?y) (q ?y)))", "(and (p ?x) (q ?x))"), "d.pddl")
    prob = problem_from_text(
        "(define (problem x) (:domain d) (:objects o1 o2 o3 o4 - t) (:init) (:goal (q o1)))", dom, "p.pddl"
    )
    with pytest.raises(InputError, match=r"^d\.pddl:3:\d+: .*more than 8 alternatives"):
        ground(dom, prob)


@pytest.mark.parametrize("command", ["reconfigure", "kernel"])
def test_recon_and_kernels_name_conditional_effects_and_exit_2(command: str, tmp_path: Path) -> None:
    plan_file = tmp_path / "p.plan"
    plan_file.write_text("(put-in book home)\n(move home office)\n")
    domain, problem = str(DATA / "briefcase-domain.pddl"), str(DATA / "briefcase-p01.pddl")
    code, _, err = run_cli(command, domain, problem, str(plan_file))
    assert code == 2
    assert "does not support conditional effects ('when'" in err and "briefcase-domain.pddl:8:" in err


def test_a_goal_only_a_conditional_effect_can_reach_is_planned() -> None:
    """Nothing but a conditional increase raises (x): the planner must not take the goal for a dead end."""
    dom = domain_from_text(
        "(define (domain c) (:predicates (on)) (:functions (x) (y))"
        " (:action switch :parameters () :precondition (not (on)) :effect (on))"
        " (:action tick :parameters () :precondition (< (y) 10)"
        "  :effect (and (increase (y) 1) (when (on) (increase (x) 1)) (when (not (on)) (decrease (x) 1)))))",
        "c.pddl",
    )
    prob = problem_from_text(
        "(define (problem c1) (:domain c) (:init (= (x) 0) (= (y) 0)) (:goal (>= (x) 3)))", dom, "c1.pddl"
    )
    task = ground(dom, prob)
    result = plan(task, timeout_s=20)
    assert result.status is PlanStatus.SOLVED
    assert predict(task, result.plan).status is Status.VALID
    assert result.plan[0].action.name == "(switch)"


def test_a_clause_the_first_round_violates_joins_the_goal() -> None:
    """The conjunctive part holds at once; the clause (x ≠ 0) does not: a second round plans for it."""
    dom = domain_from_text(
        "(define (domain g) (:functions (x)) (:action right :parameters () :precondition (< (x) 3)"
        " :effect (increase (x) 1)))",
        "g.pddl",
    )
    prob = problem_from_text(
        "(define (problem g1) (:domain g) (:init (= (x) 0)) (:goal (and (>= (x) 0) (not (= (x) 0)))))", dom
    )
    task = ground(dom, prob)
    assert len(task.goal.clauses) == 1 and task.goal.numeric
    result = plan(task, timeout_s=20)
    assert result.status is PlanStatus.SOLVED and len(result.plan) >= 1
    assert predict(task, result.plan).status is Status.VALID
