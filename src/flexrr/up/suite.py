"""UP's own engine test cases, run on engines by name (what ``up_test_cases/report.py`` does, as a library).

The cases: UP's named example problems (``unified_planning.test.examples``)
and the built-in cases of ``up_test_cases`` that load (in the 1.3 wheel the
PDDL-folder cases ship without their ``.pddl`` files and are skipped with
the reason). Modes, as in report.py: ``oneshot`` (the plan found must be
valid by UP's ``sequential_plan_validator``; no plan for an unsolvable case,
no ``UNSOLVABLE_PROVEN`` for a solvable one), ``validation`` (the engine's
verdict on every known valid and invalid plan must be UP's validator's) and
``repair`` (every invalid plan repaired into a valid one). An exception
escaping an engine is an error.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from unified_planning.engines.results import PlanGenerationResultStatus, ValidationResultStatus
from unified_planning.environment import get_environment
from unified_planning.shortcuts import OneshotPlanner, PlanRepairer, PlanValidator

MODES = ("oneshot", "validation", "repair")
_REFERENCE = "sequential_plan_validator"


@dataclass(frozen=True)
class Case:
    name: str
    problem: Any
    solvable: bool
    valid_plans: tuple[Any, ...]
    invalid_plans: tuple[Any, ...]


@dataclass(frozen=True)
class Outcome:
    """One engine on one case in one mode (validation and repair: one plan of the case)."""

    case: str
    mode: str
    engine: str
    supported: bool
    status: str
    solved: bool
    valid: bool | None  # oneshot/repair: the plan is valid by UP's validator; validation: verdicts agree
    time_s: float
    error: str = ""


@dataclass(frozen=True)
class Skipped:
    source: str
    reason: str


def _up_test_cases() -> tuple[dict[str, Any], list[Skipped]]:
    """The built-in up_test_cases that load (report.py imports them from its own folder)."""
    try:
        import up_test_cases
    except ImportError:
        return {}, [Skipped("up_test_cases", "not installed")]
    folder = os.path.dirname(up_test_cases.__file__)
    if folder not in sys.path:
        sys.path.insert(0, folder)
    out: dict[str, Any] = {}
    skipped: list[Skipped] = []
    builtin = importlib.import_module("builtin")
    for info in pkgutil.walk_packages(builtin.__path__, "builtin."):
        try:
            module = importlib.import_module(info.name)
            cases = module.get_test_cases() if hasattr(module, "get_test_cases") else {}
        except Exception as exc:  # a case folder without its files, a case for another UP version
            skipped.append(Skipped(info.name, f"{type(exc).__name__}: {exc}"))
            continue
        for name, case in cases.items():
            out[f"up_test_cases:{info.name}:{name}"] = case
    return out, skipped


def load_cases() -> tuple[list[Case], list[Skipped]]:
    """UP's example problems and the loadable up_test_cases, each problem once."""
    from unified_planning.test.examples import get_example_problems

    get_environment().credits_stream = None
    raw: dict[str, Any] = {f"examples:{n}": c for n, c in get_example_problems().items()}
    extra, skipped = _up_test_cases()
    raw.update(extra)
    seen: set[str] = set()
    cases: list[Case] = []
    for name, c in raw.items():
        key = str(c.problem)
        if key in seen:
            continue
        seen.add(key)
        cases.append(Case(name, c.problem, c.solvable, tuple(c.valid_plans), tuple(c.invalid_plans)))
    return cases, skipped


def _reference_valid(problem: Any, plan: Any) -> bool | None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            with PlanValidator(name=_REFERENCE) as validator:
                validator.error_on_failed_checks = False
                status = validator.validate(problem, plan).status
        except Exception:
            return None
    return bool(status is ValidationResultStatus.VALID)


def _plan_outcome(case: Case, mode: str, engine: str, result: Any, t: float) -> Outcome:
    status = result.status
    solved = result.plan is not None
    valid = _reference_valid(case.problem, result.plan) if solved else None
    error = ""
    if solved and not case.solvable:
        error = "a plan for an unsolvable problem"
    elif solved and valid is False:
        error = "the plan is not valid by UP's validator"
    elif not solved and case.solvable and status is PlanGenerationResultStatus.UNSOLVABLE_PROVEN:
        error = "UNSOLVABLE_PROVEN on a solvable problem"
    elif not solved and status is PlanGenerationResultStatus.INTERNAL_ERROR:
        error = "INTERNAL_ERROR: " + "; ".join(m.message for m in result.log_messages or [])
    supported = status is not PlanGenerationResultStatus.UNSUPPORTED_PROBLEM
    return Outcome(case.name, mode, engine, supported, status.name, solved, valid, t, error)


def run_oneshot(
    case: Case, engine: str, timeout: float, params: dict[str, Any] | None = None
) -> Outcome | None:
    with OneshotPlanner(name=engine, params=params or {}) as planner:
        if not planner.supports(case.problem.kind):
            return None
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result = planner.solve(case.problem, timeout=timeout)
        except Exception as exc:
            return Outcome(case.name, "oneshot", engine, True, "CRASH", False, None, 0.0, repr(exc))
        return _plan_outcome(case, "oneshot", engine, result, time.perf_counter() - t0)


def run_validation(case: Case, engine: str) -> Iterator[Outcome]:
    with PlanValidator(name=engine) as validator:
        if not validator.supports(case.problem.kind):
            return
        for i, plan in enumerate((*case.valid_plans, *case.invalid_plans)):
            name = f"{case.name} [{i}]"
            t0 = time.perf_counter()
            try:
                result = validator.validate(case.problem, plan)
            except Exception as exc:
                yield Outcome(name, "validation", engine, True, "CRASH", False, None, 0.0, repr(exc))
                continue
            t = time.perf_counter() - t0
            if result.status is ValidationResultStatus.UNKNOWN:
                yield Outcome(name, "validation", engine, False, "UNKNOWN", False, None, t)
                continue
            reference = _reference_valid(case.problem, plan)
            agree = (
                None if reference is None else reference == (result.status is ValidationResultStatus.VALID)
            )
            error = "" if agree is not False else f"says {result.status.name}, UP's validator does not"
            yield Outcome(name, "validation", engine, True, result.status.name, False, agree, t, error)


def run_repair(case: Case, engine: str, params: dict[str, Any]) -> Iterator[Outcome]:
    with PlanRepairer(name=engine, params=params) as repairer:
        if not repairer.supports(case.problem.kind):
            return
        for i, plan in enumerate(case.invalid_plans):
            name = f"{case.name} [{i}]"
            t0 = time.perf_counter()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    result = repairer.repair(case.problem, plan)
            except Exception as exc:
                yield Outcome(name, "repair", engine, True, "CRASH", False, None, 0.0, repr(exc))
                continue
            yield _plan_outcome(
                Case(name, case.problem, case.solvable, (), ()),
                "repair",
                engine,
                result,
                time.perf_counter() - t0,
            )


def run(
    cases: list[Case], engine: str, mode: str, timeout: float = 5.0, params: dict[str, Any] | None = None
) -> list[Outcome]:
    """Every case for ``engine`` in ``mode``; cases the engine declares unsupported are left out."""
    out: list[Outcome] = []
    for case in cases:
        if mode == "oneshot":
            one = run_oneshot(case, engine, timeout, params)
            if one is not None:
                out.append(one)
        elif mode == "validation":
            out.extend(run_validation(case, engine))
        elif mode == "repair":
            budget = {"recon_timeout": timeout, "replan_timeout": timeout, **(params or {})}
            out.extend(run_repair(case, engine, budget))
        else:
            raise ValueError(f"unknown mode {mode!r} (known: {', '.join(MODES)})")
    return out
