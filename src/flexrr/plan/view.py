"""The planning view of a task with disjunctive preconditions or goals: conjunctive operators only.

The search and its heuristics read conjunctive preconditions and goals. As
Fast Downward's translator does, a ground action whose precondition keeps
disjunctions after grounding (:class:`~flexrr.task.task.Clause`) is split
into one variant per choice of an alternative in each clause, with the same
name; a contradictory choice is dropped. A disjunctive goal is compiled into
*goal actions* (Gazen and Knoblock's compilation): clause i of the goal is
achieved by one action per alternative, which needs the alternative, the
conjunctive part of the goal and clause i-1's atom, and adds clause i's
atom; the goal becomes the last clause's atom. The first goal action also
locks the task (every real action needs the lock to be false), so the goal
actions come last and the state they check is the final one. A plan of the
view maps back to the task by dropping the goal actions and naming each
variant's action.

Splitting multiplies alternatives; more than :data:`MAX_VARIANTS` variants
of one ground action is refused with a clear error rather than compiled.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import product

from flexrr.errors import InputError
from flexrr.lang.model import DEFAULT_MODALITY
from flexrr.task.plan import Plan, Step
from flexrr.task.task import Conjunct, Goal, GroundAction, GroundModality, Task

#: At most this many conjunctive variants of one ground action.
MAX_VARIANTS = 1024
#: The schema of the goal actions (not a PDDL name, so it cannot clash with the domain's).
GOAL_SCHEMA = "#goal"


@dataclass(frozen=True, eq=False)
class View:
    """A conjunctive copy of a task and goal, and the way back for its plans."""

    original: Task
    goal_of: Goal  # the goal the view was made for
    task: Task
    goal: Goal

    def back(self, plan: Plan) -> Plan:
        """The plan of :attr:`task` as a plan of :attr:`original` (goal actions dropped)."""
        steps: list[Step] = []
        for step in plan:
            if step.action.schema == GOAL_SCHEMA:
                continue
            action = self.original.action_index[step.action.name]
            modality = action.modality(step.modality.name)
            assert modality is not None
            steps.append(Step(action, modality))
        return tuple(steps)


def needs_view(task: Task, goal: Goal) -> bool:
    """True when the task's actions or the goal have disjunctions left after grounding."""
    return bool(goal.clauses) or any(a.clauses for a in task.actions)


def _variants(task: Task, action: GroundAction, lock: int | None) -> list[GroundAction]:
    """``action`` split into conjunctive variants (one when it has no clauses); each needs ``lock`` false."""
    extra_neg = frozenset() if lock is None else frozenset((lock,))
    if not action.clauses:
        return [action if lock is None else replace(action, pre_neg=action.pre_neg | extra_neg)]
    count = 1
    for clause in action.clauses:
        count *= len(clause.options)
    if count > MAX_VARIANTS:
        schema = task.domain.action(action.schema)
        where = (schema.pos.line, schema.pos.column) if schema is not None else (1, 1)
        raise InputError(
            task.domain.path,
            *where,
            f"the disjunctive precondition of {action.name} splits into {count} conjunctive variants "
            f"(more than {MAX_VARIANTS}): too many to plan with",
        )
    out: list[GroundAction] = []
    for choice in product(*(c.options for c in action.clauses)):
        pos = action.pre_pos.union(*(o.pos for o in choice))
        neg = action.pre_neg.union(*(o.neg for o in choice)) | extra_neg
        if pos & neg:
            continue
        numeric = tuple(c for o in choice for c in o.numeric)
        modalities = tuple(replace(m, preconditions=(*m.preconditions, *numeric)) for m in action.modalities)
        out.append(replace(action, pre_pos=pos, pre_neg=neg, modalities=modalities, clauses=()))
    return out


def _goal_actions(goal: Goal, first: int) -> list[GroundAction]:
    """Goal actions for each clause of ``goal``; clause i's atom is ``first + i``, the lock ``first``."""
    out: list[GroundAction] = []
    for i, clause in enumerate(goal.clauses):
        done = first + i
        before: Conjunct = (
            Conjunct(goal.pos, goal.neg, goal.numeric)
            if i == 0
            else Conjunct(frozenset((done - 1,)), frozenset())
        )
        for j, option in enumerate(clause.options):
            out.append(
                GroundAction(
                    name=f"(goal-clause-{i} {j})",
                    schema=GOAL_SCHEMA,
                    args=(str(i), str(j)),
                    pre_pos=option.pos | before.pos,
                    pre_neg=option.neg | before.neg,
                    add=frozenset((done,)),
                    delete=frozenset(),
                    modalities=(GroundModality(DEFAULT_MODALITY, (*before.numeric, *option.numeric), ()),),
                )
            )
    return out


def planning_view(task: Task, goal: Goal) -> View:
    """The conjunctive view of ``task`` with ``goal`` (see the module's docstring)."""
    first = len(task.atoms)
    clauses = len(goal.clauses)
    lock = first if clauses else None
    actions = [v for a in task.actions for v in _variants(task, a, lock)]
    actions.extend(_goal_actions(goal, first))
    atoms = (*task.atoms, *(f"(goal-clause-{i})" for i in range(clauses)))
    view_goal = (
        Goal(goal.pos | {first + clauses - 1}, goal.neg, goal.numeric, goal.blocked) if clauses else goal
    )
    view = Task(
        task.domain,
        task.problem,
        atoms,
        task.fluents,
        task.static_atoms,
        task.static_values,
        tuple(actions),
        task.init,
        view_goal,
        task.tolerance,
    )
    return View(task, goal, view, view_goal)
