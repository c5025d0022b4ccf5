"""Cost accumulators that a problem leaves undefined start at 0.

IPC domains count a plan's cost in a fluent such as ``(total-cost)`` that
effects only increase: no condition, goal, assignment or metric reads it.
Some problems never initialise it (fo-counters of the IPC-2023 numeric track,
p02-p20). In PDDL 2.1 every step that increases an undefined fluent is
undefined, so such a problem would have no valid plan at all, although its
accumulator cannot decide which plans reach the goal. ENHSP starts such
fluents at 0; so does flexrr, for a function without parameters that no
condition, goal or effect's right-hand side reads (the metric may: it only
ranks plans), and warns.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from flexrr.lang import model as m


def expr_functions(e: m.Expr) -> Iterator[str]:
    """The functions an expression reads."""
    if isinstance(e, m.FluentTerm):
        yield e.function
    elif isinstance(e, m.Op):
        for a in e.args:
            yield from expr_functions(a)


def formula_functions(f: m.Formula) -> Iterator[str]:
    """The functions a condition reads."""
    if isinstance(f, m.Comparison):
        yield from expr_functions(f.lhs)
        yield from expr_functions(f.rhs)
    elif isinstance(f, (m.And, m.Or)):
        for item in f.items:
            yield from formula_functions(item)
    elif isinstance(f, m.Quantified):
        yield from formula_functions(f.body)


def _effects_read(effects: Iterable[m.NumericEffect]) -> Iterator[str]:
    """What numeric effects read: their right-hand sides, and the fluent an ``assign`` overwrites is not."""
    for e in effects:
        yield from expr_functions(e.expr)


def _action_reads(a: m.Action) -> Iterator[str]:
    for f in (*a.num_preconditions, *a.formulas, *a.over_all):
        yield from formula_functions(f)
    yield from _effects_read(a.num_effects)
    for mod in a.modalities:
        for c in mod.preconditions:
            yield from formula_functions(c)
        yield from _effects_read(mod.effects)
    for ce in a.conditional:
        for f in ce.condition:
            yield from formula_functions(f)
        yield from _effects_read(ce.num_effects)


def read_functions(domain: m.Domain, problem: m.Problem) -> frozenset[str]:
    """Every function that a condition, a goal or an effect's right-hand side reads (not the metric)."""
    read: set[str] = set()
    for a in domain.actions:
        read.update(_action_reads(a))
    for g in (*problem.goal, *problem.goal_formulas):
        read.update(formula_functions(g))
    return frozenset(read)


def undefined_accumulators(domain: m.Domain, problem: m.Problem) -> tuple[str, ...]:
    """Functions without parameters that nothing reads and that ``problem`` leaves undefined."""
    defined = {f.function for f, _ in problem.init_values if not f.args}
    read = read_functions(domain, problem)
    return tuple(
        f.name for f in domain.functions if not f.parameters and f.name not in read and f.name not in defined
    )
