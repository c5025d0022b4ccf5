"""ActS, the action supervisor of thesis Ch. 9: knowledge base, status, rules, chronicles, active control.

The modules follow Fig. 9.5: :mod:`~flexrr.acts.knowledge` (the KB and its
``.kb`` files), :mod:`~flexrr.acts.status` (Status Estimator),
:mod:`~flexrr.acts.interpret` (Status Interpreter), :mod:`~flexrr.acts.chronicle`
(Temporal Reasoner), :mod:`~flexrr.acts.control` (Active Controller) and the
façade :mod:`~flexrr.acts.acts` that runs one tick of them all.
"""

from flexrr.acts.acts import ActS, Tick, invariant_from_action, speed_of
from flexrr.acts.chronicle import Recognition, TemporalReasoner
from flexrr.acts.control import ActiveController, Heuristic
from flexrr.acts.interpret import StatusInterpreter, TimedEvent
from flexrr.acts.knowledge import Direction, KnowledgeBase, load_knowledge, parse_knowledge
from flexrr.acts.status import Status, StatusEstimator

__all__ = [
    "ActS",
    "ActiveController",
    "Direction",
    "Heuristic",
    "KnowledgeBase",
    "Recognition",
    "Status",
    "StatusEstimator",
    "StatusInterpreter",
    "TemporalReasoner",
    "Tick",
    "TimedEvent",
    "invariant_from_action",
    "load_knowledge",
    "parse_knowledge",
    "speed_of",
]
