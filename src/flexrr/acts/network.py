"""The simple temporal network of a chronicle's constraints: its minimal form, or None when none holds.

Apart from :mod:`flexrr.acts.chronicle` so that the knowledge checker can use it without a cycle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from flexrr.acts.knowledge import Difference

Bound = tuple[float, bool]  # (w, strict): t_j - t_i <= w, or < w when strict
UNBOUNDED: Bound = (math.inf, False)


def tighter(a: Bound, b: Bound) -> bool:
    return a[0] < b[0] or (a[0] == b[0] and a[1] and not b[1])


def minimal_network(n: int, constraints: Sequence[Difference]) -> list[list[Bound]] | None:
    """``d[i][j]``: the tightest bound on t_j - t_i that the constraints imply; None when they cannot hold."""
    d: list[list[Bound]] = [[(0.0, False) if i == j else UNBOUNDED for j in range(n)] for i in range(n)]
    for c in constraints:
        if tighter((c.bound, c.strict), d[c.i][c.j]):
            d[c.i][c.j] = (c.bound, c.strict)
    for k in range(n):
        for i in range(n):
            dik = d[i][k]
            if dik[0] == math.inf:
                continue
            for j in range(n):
                dkj = d[k][j]
                via = (dik[0] + dkj[0], dik[1] or dkj[1])
                if tighter(via, d[i][j]):
                    d[i][j] = via
    for i in range(n):
        if tighter(d[i][i], (0.0, False)):
            return None
    return d
