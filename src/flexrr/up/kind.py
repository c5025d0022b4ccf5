"""What flexrr supports, as UP problem kinds: precisely what its model expresses, nothing it does not.

flexrr's model (:mod:`flexrr.lang.model`) is PDDL 2.1 level 2 with modalities:
typed objects, truth-valued and numeric fluents, preconditions and goals of
literals (negative ones included), object equalities and numeric comparisons
(linear or not), add/delete effects and numeric assignments, increases and
decreases whose right-hand sides read any fluent. Disjunctions, implications,
``exists``/``forall`` conditions and conditional/``forall`` effects (:data:`ADL`)
are compiled at grounding: the planner and the predictor (the ``flexrr``
engine) take them, ReCon and kernel regression (the ``flexrr-repair``
engine) do not. Not in it at all: time, processes and events, object-valued
fluents, parameters that are not objects, hierarchies, multiple agents,
trajectory constraints, state invariants and simulated effects.
"""

from __future__ import annotations

from typing import Any

from unified_planning.model import ProblemKind
from unified_planning.model.problem_kind_versioning import LATEST_PROBLEM_KIND_VERSION

#: (category, feature) pairs of the kind every flexrr engine supports.
SUPPORTED: tuple[tuple[str, str], ...] = (
    ("problem_class", "ACTION_BASED"),
    ("problem_type", "SIMPLE_NUMERIC_PLANNING"),
    ("problem_type", "GENERAL_NUMERIC_PLANNING"),
    ("typing", "FLAT_TYPING"),
    ("typing", "HIERARCHICAL_TYPING"),
    ("fluents_type", "INT_FLUENTS"),
    ("fluents_type", "REAL_FLUENTS"),
    ("conditions_kind", "NEGATIVE_CONDITIONS"),
    ("conditions_kind", "EQUALITIES"),
    ("effects_kind", "INCREASE_EFFECTS"),
    ("effects_kind", "DECREASE_EFFECTS"),
    ("effects_kind", "STATIC_FLUENTS_IN_NUMERIC_ASSIGNMENTS"),
    ("effects_kind", "FLUENTS_IN_NUMERIC_ASSIGNMENTS"),
    ("initial_state", "UNDEFINED_INITIAL_NUMERIC"),  # unless a step reads the undefined value: convert.py
    ("numbers", "BOUNDED_TYPES"),  # compiled into preconditions: convert.py
)

#: PDDL 2.1 level-2 constructs: the planner and the predictor take them, ReCon does not.
ADL: tuple[tuple[str, str], ...] = (
    ("conditions_kind", "DISJUNCTIVE_CONDITIONS"),
    ("conditions_kind", "EXISTENTIAL_CONDITIONS"),
    ("conditions_kind", "UNIVERSAL_CONDITIONS"),
    ("effects_kind", "CONDITIONAL_EFFECTS"),
    ("effects_kind", "FORALL_EFFECTS"),
)

#: The planner is satisficing: it accepts these metrics and does not optimise them.
METRICS: tuple[tuple[str, str], ...] = (
    ("quality_metrics", "PLAN_LENGTH"),
    ("quality_metrics", "ACTIONS_COST"),
    ("quality_metrics", "FINAL_VALUE"),
    ("actions_cost_kind", "STATIC_FLUENTS_IN_ACTIONS_COST"),
    ("actions_cost_kind", "FLUENTS_IN_ACTIONS_COST"),
    ("actions_cost_kind", "INT_NUMBERS_IN_ACTIONS_COST"),
    ("actions_cost_kind", "REAL_NUMBERS_IN_ACTIONS_COST"),
)

#: Why each feature that UP's test cases use is not supported by any flexrr engine (the README's table).
WHY_NOT: dict[str, str] = {
    "FLUENTS_IN_BOOLEAN_ASSIGNMENTS": "an atom is added or deleted, never assigned an expression",
    "STATIC_FLUENTS_IN_BOOLEAN_ASSIGNMENTS": "an atom is added or deleted, never assigned an expression",
    "OBJECT_FLUENTS": "fluents are truth values or numbers",
    "CONTINUOUS_TIME": "plans are sequential; no durative actions",
    "DISCRETE_TIME": "plans are sequential; no durative actions",
    "PROCESSES": "no processes or events (PDDL+)",
    "HIERARCHICAL": "no task networks",
    "ACTION_BASED_MULTI_AGENT": "one agent",
    "SCHEDULING": "not a planning problem in flexrr's sense",
    "TAMP": "no motion planning",
    "SIMULATED_EFFECTS": "effects must be known to the model (the predictor simulates them)",
    "STATE_INVARIANTS": "no state constraints",
    "TRAJECTORY_CONSTRAINTS": "no trajectory constraints",
    "UNDEFINED_INITIAL_SYMBOLIC": "object-valued fluents are not supported",
    "BOOL_ACTION_PARAMETERS": "action parameters are objects",
    "BOUNDED_INT_ACTION_PARAMETERS": "action parameters are objects",
    "UNBOUNDED_INT_ACTION_PARAMETERS": "action parameters are objects",
    "REAL_ACTION_PARAMETERS": "action parameters are objects",
    "BOOL_FLUENT_PARAMETERS": "fluent parameters are objects",
    "BOUNDED_INT_FLUENT_PARAMETERS": "fluent parameters are objects",
}

#: Why ``flexrr-repair`` does not take the :data:`ADL` features (``flexrr`` does).
REPAIR_WHY_NOT: dict[str, str] = {
    "DISJUNCTIVE_CONDITIONS": "ReCon's encodings need conjunctive preconditions and goals (Def. 1)",
    "EXISTENTIAL_CONDITIONS": "an existential is a disjunction over the objects (see above)",
    "UNIVERSAL_CONDITIONS": "negated, a universal is a disjunction (see above)",
    "CONDITIONAL_EFFECTS": "ReCon's layers assume unconditional effects (Def. 3)",
    "FORALL_EFFECTS": "compiled into conditional effects (see above)",
}


def _features(metrics: bool, adl: bool) -> tuple[tuple[str, str], ...]:
    return (*SUPPORTED, *(METRICS if metrics else ()), *(ADL if adl else ()))


def supported_kind(metrics: bool = True, adl: bool = True) -> Any:
    """The ProblemKind flexrr supports; ``metrics``: with the metrics a satisficing engine accepts;
    ``adl``: with the :data:`ADL` constructs (the planner and the predictor; not ReCon)."""
    kind = ProblemKind(version=LATEST_PROBLEM_KIND_VERSION)
    for category, feature in _features(metrics, adl):
        getattr(kind, f"set_{category}")(feature)
    return kind


def unsupported_features(kind: Any, metrics: bool = True, adl: bool = True) -> list[str]:
    """The features of ``kind`` that flexrr does not support (empty when it supports the kind)."""
    allowed = {feature for _, feature in _features(metrics, adl)}
    return sorted(f for f in kind.features if f not in allowed)
