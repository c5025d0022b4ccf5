"""Agent decomposition of a skeleton search: each goal given to one agent, each agent's part planned alone.

Found automatically, as in agent decomposition-based planning (Crosby,
Rovatsos and Petrick, ICAPS 2013): the *agents* are the objects of one
declared type of which every ground action names exactly one (ZenoTravel's
aircraft). Each goal atom false at the start goes to one agent, the
numeric goal conditions on fluents only one agent's actions change go to
that agent, and the others (with the negative goal atoms) to the last
agent with work. The agents' parts are then planned one after the other,
each from the state the parts before it left, with that agent's operators
only: a search over one aircraft and a few passengers instead of the whole
fleet, and the skeleton is their concatenation (a sequential plan: every
part applies where it starts, so the whole reaches every part's goal).

Which agent gets a goal decides the routes. Two scores, per agent and
goal atom, from the agent's relaxed exploration of the start state with
budget costs:

* *contact*: the cheapest operator of the agent that adds or deletes an
  atom of the goal's predicate about the goal's first object (``board`` for
  ``(located p c)``): the agent that reaches the object first. On the
  generated ZenoTravel problems this gives each passenger the aircraft
  nearest to them, and the routes planned from it allocate where every
  search over the whole fleet fails (n11 s1, n12 s2, n13 s2: at once);
* *delivery*: the goal atom's own cost for the agent (cheaper aircraft
  then take more passengers).

Round 0 of plan-then-allocate uses contact, round 1 delivery, later rounds
either (in turn) with each score multiplied by a factor drawn in
[:data:`SPREAD_LOW`, :data:`SPREAD_HIGH`], seeded by the round: another
assignment, another skeleton.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from flexrr.deadline import Deadline
from flexrr.plan.heuristic import Heuristic, NumericRelaxation, PlanningGoal
from flexrr.plan.relaxed import RelaxedTask, ge_forms
from flexrr.plan.search import SearchOptions, SearchResult, SearchStatus, best_first, is_goal
from flexrr.plan.step import successor
from flexrr.task.expr import NumCondition
from flexrr.task.task import State, Task

#: Later rounds multiply each agent's score for a goal by a factor drawn in this range.
SPREAD_LOW = 0.6
SPREAD_HIGH = 1.6


def agent_objects(task: Task) -> tuple[str, ...]:
    """The objects of the first declared type (two or more of them) of which every ground action names
    exactly one, sorted; none when no type qualifies."""
    by_type: dict[str, list[str]] = {}
    for obj, kind in (*task.domain.constants, *task.problem.objects):
        by_type.setdefault(kind, []).append(obj)
    for kind, _ in (*task.domain.types, ("object", "")):
        members = set(by_type.get(kind, ()))
        if len(members) < 2 or not task.actions:
            continue
        if all(sum(1 for arg in action.args if arg in members) == 1 for action in task.actions):
            return tuple(sorted(members))
    return ()


@dataclass(frozen=True, slots=True)
class Agent:
    """One agent: its operators as a task of their own, and each one's operator in the whole task."""

    name: str
    relaxed: RelaxedTask
    to_main: tuple[int, ...]


class Decomposition:
    """The agents of a task, which goal parts each can take, and their scores for the goal atoms."""

    def __init__(
        self,
        relaxed: RelaxedTask,
        start: State,
        goal: PlanningGoal,
        costs: Sequence[float],
        names: Sequence[str],
    ) -> None:
        self.relaxed = relaxed
        self.goal = goal
        task = relaxed.task
        index = {(id(op.action), op.modality.name): op.index for op in relaxed.operators}
        self.agents = tuple(_agent(relaxed, index, name) for name in names)
        self.pending = tuple(a for a in goal.atoms if a not in start.atoms)
        self.owned, self.shared = _owners(relaxed, goal.conditions, self.agents)
        self.contact: list[list[float]] = []
        self.delivery: list[list[float]] = []
        for agent in self.agents:
            sub_costs = [costs[m] for m in agent.to_main]
            probe = NumericRelaxation(
                agent.relaxed, PlanningGoal(self.pending, (), (), ()), "hadd", costs=sub_costs
            )
            reached = probe.explore(start).atom_cost
            self.delivery.append([reached[a] for a in self.pending])
            self.contact.append([_contact(agent.relaxed, task, a, reached, sub_costs) for a in self.pending])

    def assignment(self, round_: int) -> list[list[int]] | None:
        """Per agent, the goal atoms it takes in this round (module docstring), each among the agents that
        can reach it alone (a finite delivery cost); None when an atom has none."""
        scores = self.contact if round_ % 2 == 0 else self.delivery
        rng = random.Random(f"flexrr.plan.agents/{round_}")
        out: list[list[int]] = [[] for _ in self.agents]
        for k, atom in enumerate(self.pending):
            spread = [1.0 if round_ < 2 else rng.uniform(SPREAD_LOW, SPREAD_HIGH) for _ in self.agents]
            able = [i for i in range(len(self.agents)) if self.delivery[i][k] < math.inf]
            if not able:
                return None
            out[min(able, key=lambda i: (scores[i][k] * spread[i], i))].append(atom)
        return out

    def parts(self, assigned: Sequence[Sequence[int]]) -> list[tuple[Agent, PlanningGoal]]:
        """The agents with work, in order, each with its goal (the last one also the shared parts)."""
        working = [i for i, atoms in enumerate(assigned) if atoms or self.owned[i]]
        if not working:
            working = [0]
        out: list[tuple[Agent, PlanningGoal]] = []
        for i in working:
            last = i == working[-1]
            conditions = (*self.owned[i], *(self.shared if last else ()))
            agent = self.agents[i]
            forms = tuple(dict.fromkeys(agent.relaxed.form_id(f) for c in conditions for f in ge_forms(c)))
            neg = self.goal.neg_atoms if last else ()
            out.append((agent, PlanningGoal(tuple(assigned[i]), neg, forms, conditions)))
        return out


def _agent(relaxed: RelaxedTask, index: dict[tuple[int, str], int], name: str) -> Agent:
    """Agent ``name``'s operators as a task of their own; ``index`` maps (action id, modality) to the whole
    task's operators."""
    actions = tuple(a for a in relaxed.task.actions if name in a.args)
    sub = RelaxedTask(replace(relaxed.task, actions=actions))
    return Agent(name, sub, tuple(index[(id(op.action), op.modality.name)] for op in sub.operators))


def _owners(
    relaxed: RelaxedTask, conditions: Sequence[NumCondition], agents: Sequence[Agent]
) -> tuple[list[tuple[NumCondition, ...]], tuple[NumCondition, ...]]:
    """Per agent, the conditions on fluents only its operators change; and the rest."""
    changed = [{e.target for op in agent.relaxed.operators for e in op.modality.effects} for agent in agents]
    owned: list[list[NumCondition]] = [[] for _ in agents]
    shared: list[NumCondition] = []
    for c in conditions:
        fluents = c.expr.fluents()
        who = [i for i, touched in enumerate(changed) if fluents & touched]
        if len(who) == 1:
            owned[who[0]].append(c)
        else:
            shared.append(c)
    return [tuple(o) for o in owned], tuple(shared)


def _contact(
    sub: RelaxedTask, task: Task, atom: int, reached: Sequence[float], costs: Sequence[float]
) -> float:
    """The cheapest operator of ``sub`` that adds or deletes an atom of ``atom``'s predicate about its
    first object (its preconditions' summed costs plus its own); the atom's own cost if none does."""
    words = task.atoms[atom].strip("()").split()
    best = math.inf
    for op in sub.operators:
        for other in (*op.action.add, *op.action.delete):
            if task.atoms[other].strip("()").split()[:2] == words[:2]:
                best = min(best, sum(reached[a] for a in op.pre_atoms) + costs[op.index])
                break
    return best if best < math.inf else reached[atom]


HeuristicsFor = Callable[[RelaxedTask, PlanningGoal, Sequence[float]], list[Heuristic]]


def decomposed(
    decomposition: Decomposition,
    start: State,
    round_: int,
    heuristics: HeuristicsFor,
    options: SearchOptions,
    costs: Sequence[float],
    deadline: Deadline,
) -> SearchResult:
    """The agents' parts of this round's assignment planned in turn; their concatenation, in the whole
    task's operators (TIMEOUT when a goal atom has no agent, or a part finds none in its share of the time)."""
    assigned = decomposition.assignment(round_)
    if assigned is None:  # no proof of anything: the whole fleet may still do it
        return SearchResult(SearchStatus.TIMEOUT, (), 0, 0, 0, 0.0, math.inf)
    parts = decomposition.parts(assigned)
    main = decomposition.relaxed.operators
    state, plan = start, []
    expanded = generated = evaluated = 0
    h_init = math.inf
    t0 = deadline.clock()
    tol = decomposition.relaxed.task.tolerance
    for k, (agent, goal) in enumerate(parts):
        sub_costs = [costs[m] for m in agent.to_main]
        found = best_first(
            agent.relaxed,
            state,
            goal,
            heuristics(agent.relaxed, goal, sub_costs),
            replace(options, costs=sub_costs),
            deadline.within(deadline.left() / (len(parts) - k)),
        )
        expanded, generated = expanded + found.expanded, generated + found.generated
        evaluated += found.evaluated
        h_init = found.h_init if k == 0 else h_init
        if found.status is not SearchStatus.SOLVED:
            status = SearchStatus.TIMEOUT  # another assignment may do: no proof
            return SearchResult(status, (), expanded, generated, evaluated, deadline.clock() - t0, h_init)
        for op in found.operators:
            step = main[agent.to_main[op.index]]
            state = successor(state, step, tol)
            plan.append(step)
    # a later part may have undone an earlier one's goal: then no skeleton
    status = SearchStatus.SOLVED if is_goal(decomposition.goal, state, tol) else SearchStatus.TIMEOUT
    return SearchResult(
        status,
        tuple(plan) if status is SearchStatus.SOLVED else (),
        expanded,
        generated,
        evaluated,
        deadline.clock() - t0,
        h_init,
    )
