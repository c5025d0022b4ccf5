"""Which ADL constructs a grounded task uses, for the stages that cannot use them (ReCon, kernels).

ReCon's encodings and the kernels' regression read conjunctive preconditions
and goals and unconditional effects. :func:`refuse_compound` stops them with
an :class:`~flexrr.errors.InputError` at the construct's action (or the
goal) when a plan step or the goal has disjunctions or conditional effects
left after grounding (static ones are folded away and do not count).
"""

from __future__ import annotations

from flexrr.errors import InputError
from flexrr.lang.parse import section_position
from flexrr.task.plan import Plan
from flexrr.task.task import Goal, GroundAction, Task

CONDITIONAL = "conditional effects ('when', 'forall' effects)"
DISJUNCTIVE = "disjunctive or quantified preconditions ('or', 'imply', 'exists', 'forall')"
DISJUNCTIVE_GOAL = "a disjunctive or quantified goal ('or', 'imply', 'exists', 'forall')"


def _construct(action: GroundAction) -> str | None:
    if action.conditional:
        return CONDITIONAL
    if action.clauses:
        return DISJUNCTIVE
    return None


def refuse_compound(task: Task, plan: Plan, who: str, goal: Goal | None = None) -> None:
    """Raise an InputError naming the first construct ``who`` (e.g. ``"ReCon"``) cannot use."""
    for step in plan:
        what = _construct(step.action)
        if what is None:
            continue
        schema = task.domain.action(step.action.schema)
        line, column = (schema.pos.line, schema.pos.column) if schema is not None else (1, 1)
        raise InputError(
            task.domain.path,
            line,
            column,
            f"{who} does not support {what}: step {step.action.name} has them",
        )
    wanted = task.goal if goal is None else goal
    if wanted.clauses:
        path = task.problem.path
        raise InputError(path, *section_position(path, "goal"), f"{who} does not support {DISJUNCTIVE_GOAL}")
