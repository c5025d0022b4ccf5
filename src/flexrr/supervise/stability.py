"""Plan distance and stability (§4.5.1 of the thesis).

The distance D[π', π] is the cheapest way to turn π' into π with four
operations: insert or delete an action (cost α), change the modality of an
action (γ), swap two neighbouring actions (θ). It is computed by the
Lowrance–Wagner recurrence for the Damerau–Levenshtein distance (adjacent
transpositions, which may be separated by insertions and deletions), with a
substitution allowed only between two occurrences of the same action, costing
γ when their modalities differ. With α ≤ θ (so 2θ ≥ 2α) the distance is a
metric: symmetric and satisfying the triangle inequality — the restricted
"optimal string alignment" variant is not.

stability(π', π) = (cost of the trivial transformation − D) / trivial, where
the trivial transformation deletes all of π' and inserts all of π:
α·(|π'| + |π|). Defaults α = 5, γ = 1, θ = 6 (Fig. 4.5-4.6).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

# A plan for this module: (action, modality) pairs, action as its ground text
Item = tuple[str, str]


@dataclass(frozen=True, slots=True)
class Costs:
    alpha: float = 5.0  # insert / delete an action
    gamma: float = 1.0  # change a modality
    theta: float = 6.0  # swap two neighbours

    def __post_init__(self) -> None:
        if min(self.alpha, self.gamma, self.theta) < 0:
            raise ValueError("costs must be non-negative")


def distance(a: Sequence[Item], b: Sequence[Item], costs: Costs = Costs()) -> float:
    """The least cost of transforming plan ``a`` into plan ``b``."""
    alpha, gamma, theta = costs.alpha, costs.gamma, costs.theta
    m, n = len(a), len(b)
    inf = math.inf
    # d has a border row/column of inf (index 0) as in Lowrance-Wagner; d[i+1][j+1] = D(a[:i], b[:j])
    d = [[inf] * (n + 2) for _ in range(m + 2)]
    for i in range(m + 1):
        d[i + 1][1] = i * alpha
    for j in range(n + 1):
        d[1][j + 1] = j * alpha
    last_row: dict[str, int] = {}
    for i in range(1, m + 1):
        last_col = 0
        ai_action, ai_mod = a[i - 1]
        for j in range(1, n + 1):
            bj_action, bj_mod = b[j - 1]
            i1 = last_row.get(bj_action, 0)
            j1 = last_col
            if ai_action == bj_action:
                substitution = 0.0 if ai_mod == bj_mod else gamma
                last_col = j
            else:
                substitution = inf
            best = min(d[i][j] + substitution, d[i][j + 1] + alpha, d[i + 1][j] + alpha)
            if i1 > 0 and j1 > 0:
                # a[i1] ~ b[j] and a[i] ~ b[j1]: swap them, pay for the modalities that still differ
                remods = (gamma if a[i1 - 1][1] != bj_mod else 0.0) + (
                    gamma if ai_mod != b[j1 - 1][1] else 0.0
                )
                swap = d[i1][j1] + (i - i1 - 1) * alpha + theta + (j - j1 - 1) * alpha + remods
                best = min(best, swap)
            d[i + 1][j + 1] = best
        last_row[ai_action] = i
    return d[m + 1][n + 1]


def trivial_cost(a: Sequence[Item], b: Sequence[Item], costs: Costs = Costs()) -> float:
    """Cost of deleting all of ``a`` and inserting all of ``b``."""
    return costs.alpha * (len(a) + len(b))


def stability(a: Sequence[Item], b: Sequence[Item], costs: Costs = Costs()) -> float:
    """(trivial − D) / trivial: 1 for equal plans, 0 for plans with nothing in common."""
    trivial = trivial_cost(a, b, costs)
    if trivial == 0:
        return 1.0
    # D ≤ trivial always (the trivial transformation is one of those minimised over); clamp float rounding
    return min(1.0, max(0.0, (trivial - distance(a, b, costs)) / trivial))


def items(plan: Sequence[object]) -> list[Item]:
    """(action, modality) pairs of a bound plan (:class:`~flexrr.task.plan.Step` objects)."""
    out: list[Item] = []
    for step in plan:
        action = getattr(step, "action")  # noqa: B009 - Step, without importing the task stage here
        modality = getattr(step, "modality")  # noqa: B009
        out.append((action.name, modality.name))
    return out
