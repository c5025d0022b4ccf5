"""The default ReCon backend: the native search for the easy DMAPs, the MILP for the hard ones.

Most DMAPs of the §7.3 suites are answered by the depth-first search within
a few hundred nodes (the plan's own modalities first: one or two changes
suffice, or the interval bounds prove infeasibility at once), before HiGHS
has even set up. The few that need many changes take the search long (its
bounds are per variable, and a fewest-changes proof must rule out every
smaller combination) and HiGHS little (its LP relaxation is the knapsack's).
So, in one process and one after the other (no parallel workers competing
for the cores):

1. the search, with a budget of :data:`SEARCH_NODES` nodes — a budget of work,
   not of time, so that which backend answers does not depend on the
   machine's load;
2. if it gave no definitive answer, the MILP with what is left of the time
   budget, warm-started from the search's best assignment if it found one;
3. if the MILP cannot encode the instance (a non-linear condition or effect),
   the search again, without a node budget, for the rest of the time.

An objective (§7.4) goes to the MILP first: the search proves optima slowly.

Without HiGHS (a default install: it is the ``[milp]`` extra) the search runs
alone, without a node budget, for the whole time budget: it is complete, so
its answers are as definitive (an infeasibility proved, the fewest changes or
an objective's optimum where asked), only slower, possibly past the time
budget (a ``TIMEOUT``, with the best reconfiguration found if any), on the few
DMAPs that need many changes.
"""

from __future__ import annotations

from dataclasses import replace

from flexrr.recon.backends.milp import MilpBackend, available
from flexrr.recon.backends.search import SearchBackend
from flexrr.recon.dmap import DmapInstance
from flexrr.recon.result import Answer, BackendAnswer, Request, proven_by_invariants

#: The search's budget before the MILP takes over: about 40 ms of CPU on the development machine; on the
#: §7.3 suites it leaves 3 of 630 DMAPs (fewest-changes proofs of 8-9 changes) to the MILP.
SEARCH_NODES = 8000


def definitive(answer: BackendAnswer, request: Request) -> bool:
    """A proof of infeasibility, or a reconfiguration that is all the request asks for."""
    if answer.status is Answer.INFEASIBLE:
        return True
    wants_optimum = request.minimal_change or request.objective is not None
    return answer.status is Answer.RECONFIGURED and (bool(answer.optimal) or not wants_optimum)


def _tagged(answer: BackendAnswer, backend: str, nodes: int = 0) -> BackendAnswer:
    detail = f"{backend}: {answer.detail}" if answer.detail else backend
    return replace(answer, detail=detail, nodes=answer.nodes + nodes)


class AutoBackend:
    name = "auto"
    bounds_changes = False

    def __init__(self, search_nodes: int = SEARCH_NODES) -> None:
        self.search_nodes = search_nodes
        self._first = SearchBackend(node_limit=search_nodes)
        self._milp = MilpBackend() if available() else None
        self._search = SearchBackend()

    def solve(self, instance: DmapInstance, request: Request) -> BackendAnswer:
        if (proof := proven_by_invariants(instance)) is not None:
            return proof
        if self._milp is None:  # no HiGHS: the search alone, complete
            return _tagged(self._search.solve(instance, request), "search")
        deadline = request.deadline
        first: BackendAnswer | None = None
        if request.objective is None:
            first = self._first.solve(instance, request)
            if definitive(first, request):
                return _tagged(first, "search")
        found = first if first is not None and first.status is Answer.RECONFIGURED else None
        if deadline.expired():
            return _tagged(found, "search") if found else BackendAnswer(Answer.TIMEOUT, detail="budget spent")
        start = found.assignment if found else None
        nodes = first.nodes if first is not None else 0
        second = self._milp.solve(instance, replace(request, start=start))
        if second.status is not Answer.UNSUPPORTED:
            if second.status is Answer.TIMEOUT and found is not None:
                return _tagged(found, "search", 0)
            return _tagged(second, "milp", nodes)
        third = self._search.solve(instance, request)
        return _tagged(third, "search", nodes)
