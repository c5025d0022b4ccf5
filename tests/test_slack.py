"""§7.2 slack bounds (``flexrr.experiment.slack``): a witness that survives the noise, a plan that needs repair.

Each generated case is checked against the rules the module states: only
goals on noised fluents are re-drawn; the plan is partially valid at step 0
under the new bounds; the witness meets every goal with at least
``SLACK_SIGMAS`` standard deviations of the noise to spare on each re-drawn
one; the bounds a job carries rebuild exactly the same problem.
"""

from __future__ import annotations

import math

import pytest

from flexrr.experiment.cases import NOISE_LEVEL, competence_cases, load_generated, noised_fluents
from flexrr.experiment.slack import SLACK_SIGMAS, _spread, apply_bounds, with_slack
from flexrr.generate import generate
from flexrr.lang import model as m
from flexrr.lang.planfile import parse_plan_text
from flexrr.simulate.predict import Status, predict, predicted_trace
from flexrr.task.plan import bind_plan

CASES = [
    ("zenotravel", 5, 0, False),
    ("zenotravel", 9, 3, False),
    ("driverlog", 7, 1, False),
    ("driverlog", 11, 2, False),
    ("rover", 15, 0, False),
    ("rover", 16, 4, True),
]


@pytest.mark.parametrize(("domain", "size", "seed", "hard"), CASES)
def test_slack_bounds_keep_a_witness_with_room_and_the_plan_partially_valid(
    domain: str, size: int, seed: int, hard: bool
) -> None:
    raw = generate(domain, size, seed, hard=hard)
    noised = noised_fluents(domain)
    slack = None
    while slack is None:  # the first seed from ``seed`` on that gets slack bounds
        slack = with_slack(raw, noised, NOISE_LEVEL)
        if slack is None:
            seed += 1
            raw = generate(domain, size, seed, hard=hard)
    task, plan = load_generated(slack.generated)
    assert predict(task, plan).status is Status.PARTIALLY_VALID
    assert slack.generated.witness_text is not None
    witness = bind_plan(task, parse_plan_text(slack.generated.witness_text, "witness"))
    assert [s.action.name for s in witness] == [s.action.name for s in plan]  # a reconfiguration
    trace = predicted_trace(task, witness)
    assert predict(task, witness).valid
    raw_task, _ = load_generated(raw)
    assert slack.bounds, "at least one goal is re-drawn"
    for index, goal in enumerate(task.problem.goal):
        before = raw_task.problem.goal[index]
        if index not in slack.bounds:
            assert goal == before
            continue
        assert isinstance(goal, m.Comparison) and isinstance(goal.lhs, m.FluentTerm)
        assert isinstance(goal.rhs, m.Number) and goal.rhs.value == slack.bounds[index]
        assert goal.lhs.function in noised and goal.op in ("<", "<=", ">", ">=")
        name = f"({' '.join([goal.lhs.function, *(a.name for a in goal.lhs.args)])})"
        value = task.value(trace[-1], name)
        assert value is not None
        room = SLACK_SIGMAS * NOISE_LEVEL * _spread(task, trace, name)
        margin = goal.rhs.value - value if goal.op in ("<", "<=") else value - goal.rhs.value
        assert margin >= room - 1e-6
    # a job carries only the bounds: applying them to the generator's case gives the same problem
    assert apply_bounds(raw, slack.bounds).problem_text == slack.generated.problem_text


def test_competence_cases_are_partially_valid_at_step_zero_with_their_bounds() -> None:
    for domain in ("zenotravel", "driverlog", "rover"):
        for case in competence_cases(domain, limit=2):
            assert case.bounds
            task, plan = load_generated(case.generated)
            assert predict(task, plan).status is Status.PARTIALLY_VALID
            g = case.generated
            rebuilt = apply_bounds(generate(domain, g.size, g.seed, hard=g.hard), case.bounds)
            assert rebuilt.problem_text == g.problem_text
            assert all(math.isfinite(b) for b in case.bounds.values())


def test_apply_bounds_refuses_a_goal_that_is_not_a_comparison() -> None:
    raw = generate("zenotravel", 4, 0)
    with pytest.raises(ValueError, match="not a comparison"):
        apply_bounds(raw, {0: 1.0})  # goal 0 is a (located ...) atom
