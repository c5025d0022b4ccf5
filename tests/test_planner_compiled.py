"""The compiled closures of the search's hot paths compute exactly what the expression objects compute."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from flexrr.plan import compiled
from flexrr.task import expr as x
from flexrr.task.expr import EffectOp, NumCondition, NumEffect

NFLUENTS = 5
values = st.lists(
    st.one_of(st.floats(-1e6, 1e6), st.just(math.nan), st.just(0.0), st.just(-0.0)),
    min_size=NFLUENTS,
    max_size=NFLUENTS,
)
coefs = st.floats(-100, 100).filter(lambda c: c != 0)
linears = st.builds(
    lambda c0, terms: x.Linear(c0, tuple(sorted(dict(terms).items()))),
    st.floats(-1e3, 1e3),
    st.lists(st.tuples(st.integers(0, NFLUENTS - 1), coefs), max_size=5),
)
exprs = st.one_of(linears, st.builds(lambda a, b: x.NonLinear("*", (a, b)), linears, linears))


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) == math.copysign(1, b))


@given(exprs, values)
def test_an_evaluator_gives_the_same_float(e: x.NumExpr, v: list[float]) -> None:
    assert _same(compiled.evaluator(e)(v), e.evaluate(v))


@given(exprs, st.sampled_from([">=", "<=", ">", "<", "="]), values, st.sampled_from([0.0, 1e-6, 0.5]))
def test_a_condition_holds_exactly_when_the_condition_does(
    e: x.NumExpr, op: str, v: list[float], tol: float
) -> None:
    cond = NumCondition(e, op, "c")
    assert compiled.condition(cond, tol)(v) is cond.holds(v, tol)
    assert compiled.conjunction([cond, cond], tol)(v) is cond.holds(v, tol)
    assert compiled.conjunction([], tol)(v) is True


@given(exprs, st.booleans(), values)
def test_a_need_is_what_form_need_says(e: x.NumExpr, strict: bool, v: list[float]) -> None:
    from flexrr.plan.heuristic import form_need

    assert _same(compiled.need(e, strict, 1e-6)(v), form_need((e, strict), v, 1e-6))


effect_ops = st.sampled_from(list(EffectOp))
effects = st.lists(
    st.builds(lambda op, t, e: NumEffect(op, t, e, "e"), effect_ops, st.integers(0, NFLUENTS - 1), exprs),
    max_size=3,
)
constant_steps = st.lists(
    st.builds(
        lambda op, t, k: NumEffect(op, t, x.Linear(k), "e"),
        st.sampled_from([EffectOp.INCREASE, EffectOp.DECREASE]),
        st.integers(0, NFLUENTS - 1),
        st.floats(-1e3, 1e3),
    ),
    min_size=1,
    max_size=3,
)


@given(st.one_of(effects, constant_steps), values)
def test_effects_give_the_values_apply_effects_gives(effs: list[NumEffect], v: list[float]) -> None:
    got = compiled.effects(effs)(v)
    want = x.apply_effects(v, effs)
    assert isinstance(got, tuple)
    assert len(got) == len(want)
    assert all(_same(a, b) for a, b in zip(got, want, strict=True))
