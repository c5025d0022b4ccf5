"""The supervisor's reserve: goals tightened by the noise of the steps left, and the model error learnt online.

* ``recon.reconfigure.reserve_task`` tightens each linear inequality goal by
  exactly ``factor × sqrt(Σ δ²)`` and only ever tightens: a plan valid under
  it is valid under the task;
* ``reserve_level`` reads how much of a reserve a plan keeps;
* ``supervise.deviation.Deviation`` measures the noise of the fluents the
  world perturbs and sees none on the others;
* ReCon with a reserve returns a plan valid under the real goals that keeps
  at least a share of it, or falls back to the plain reconfiguration.
"""

from __future__ import annotations

import itertools
import math

import pytest

from flexrr.experiment.cases import load_generated
from flexrr.generate import generate
from flexrr.recon.reconfigure import RESERVE_LEVELS, reconfigure, reserve_level, reserve_task
from flexrr.recon.result import Answer
from flexrr.simulate.predict import predict
from flexrr.supervise.deviation import Deviation
from flexrr.supervise.environment import SimulatedEnvironment, bind_observation
from flexrr.supervise.noise import parse_noise
from flexrr.task import expr as x


def _rover(size: int = 14, seed: int = 0):  # type: ignore[no-untyped-def]
    return load_generated(generate("rover", size, seed))


def test_reserve_task_tightens_each_inequality_by_factor_times_rss() -> None:
    task, plan = _rover()
    trace = predict(task, plan, trace=True).trace
    assert trace is not None
    factors = [0.3] * len(task.goal.numeric)
    tight = reserve_task(task, trace, factors)
    assert tight is not None
    for before, after in zip(task.goal.numeric, tight.goal.numeric, strict=True):
        e, t = before.expr, after.expr
        if before.op == "=" or not isinstance(e, x.Linear):
            assert after == before
            continue
        assert isinstance(t, x.Linear) and t.terms == e.terms
        values = [e.evaluate(s.values) for s in trace]
        rss = math.sqrt(sum((b - a) ** 2 for a, b in itertools.pairwise(values)))
        sign = 1.0 if before.op in ("<", "<=") else -1.0
        assert t.const - e.const == pytest.approx(sign * 0.3 * rss)
    assert reserve_task(task, trace, [0.0] * len(factors)) is None


@pytest.mark.parametrize(("size", "seed"), [(12, 0), (14, 1), (16, 2), (18, 3)])
def test_a_plan_valid_with_a_reserve_is_valid(size: int, seed: int) -> None:
    task, plan = _rover(size, seed)
    trace = predict(task, plan, trace=True).trace
    assert trace is not None
    for factor in (0.05, 0.2, 1.0):
        tight = reserve_task(task, trace, [factor] * len(task.goal.numeric))
        assert tight is not None
        if predict(tight, plan).valid:
            assert predict(task, plan).valid
        found = reconfigure(tight, plan, 0, task.init, backend="milp")
        if found.status is Answer.RECONFIGURED and found.plan is not None:
            assert predict(task, found.plan).valid


def test_reserve_level_reads_how_much_a_plan_keeps() -> None:
    task, plan = _rover(14, 1)
    found = reconfigure(task, plan, 0, task.init, backend="milp")
    assert found.status is Answer.RECONFIGURED and found.plan is not None
    fixed = found.plan
    n = len(task.goal.numeric)
    assert reserve_level(task, fixed, task.init, 0, None, [0.0] * n) is None  # no reserve to keep
    assert reserve_level(task, fixed, task.init, 0, None, [1e6] * n) == 0.0  # none of a huge one
    level = reserve_level(task, fixed, task.init, 0, None, [0.2] * n)
    assert level is None or level in (0.0, *RESERVE_LEVELS[1:])


def test_reconfiguring_with_a_reserve_keeps_a_share_of_it_or_answers_plainly() -> None:
    for size, seed in [(12, 0), (14, 1), (16, 2), (15, 4)]:
        task, plan = _rover(size, seed)
        n = len(task.goal.numeric)
        plain = reconfigure(task, plan, 0, task.init, backend="milp")
        spared = reconfigure(task, plan, 0, task.init, backend="milp", reserve=0.2)
        assert (spared.status is Answer.RECONFIGURED) == (plain.status is Answer.RECONFIGURED)
        if spared.plan is None or spared.status is not Answer.RECONFIGURED:
            continue
        assert predict(task, spared.plan).valid
        if "of the reserve" in spared.detail:
            assert reserve_level(task, spared.plan, task.init, 0, None, [0.2] * n) != 0.0


def test_deviation_measures_the_noise_where_it_is_and_none_elsewhere() -> None:
    task, plan = _rover(18, 3)
    env = SimulatedEnvironment(task, parse_noise("time:uniform:0.1"), seed=4)
    deviation = Deviation(task)
    _, state = bind_observation(task, env.observe())
    for step in plan:
        trace = predict(task, (step,), state, trace=True).trace
        assert trace is not None
        env.execute(step)
        _, observed = bind_observation(task, env.observe())
        deviation.observe(state, trace[1], observed)
        state = observed
    sigma = {c.text: deviation.sigma(k) for k, c in enumerate(task.goal.numeric)}
    timed = [s for text, s in sigma.items() if "(time)" in text]
    assert timed and all(0.02 < s < 0.1 for s in timed)  # uniform ±10 %: rms 0.058
    assert all(s == 0.0 for text, s in sigma.items() if "(time)" not in text)
    assert deviation.factors(3.0) == [3.0 * deviation.sigma(k) for k in range(len(task.goal.numeric))]
