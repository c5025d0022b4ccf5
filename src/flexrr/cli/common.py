"""What several ``flexrr`` commands share: the task arguments, loading through the front door, output.

Commands import from here (or from :mod:`flexrr.loading`), never from :mod:`flexrr.cli.main`,
so that the command table imports a command's module only when it is chosen.
"""

from __future__ import annotations

import argparse
import sys
from importlib import import_module
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from flexrr.cli import args as cli_args
from flexrr.deadline import Deadline
from flexrr.errors import UsageError

if TYPE_CHECKING:
    from rich.console import Console

    from flexrr.lang.planfile import PlanLine
    from flexrr.task.plan import Plan
    from flexrr.task.task import State, Task

EXIT_OK, EXIT_NO, EXIT_INPUT = 0, 1, 2

#: The default tolerance of numeric comparisons (flexrr.task.task.DEFAULT_TOLERANCE, without importing it).
DEFAULT_TOLERANCE = 1e-9


class MissingExtra(UsageError):
    """A command needs an optional dependency that is not installed (exit 2, one line)."""


def need(extra: str, module: str) -> ModuleType:
    """Import ``module`` of the ``[extra]`` install, or say which ``pip install`` adds it."""
    try:
        return import_module(module)
    except ImportError:
        raise MissingExtra(f"this needs the '{extra}' extra: pip install 'flexrr[{extra}]'") from None


def add_task_arguments(
    p: argparse.ArgumentParser,
    plan: str | None = "required",
    state_help: str | None = None,
    tolerance: bool = True,
) -> None:
    """DOMAIN PROBLEM [PLAN] --state --strict [--tolerance], as the commands that load a task take them.

    ``plan`` is ``"required"``, ``"optional"`` (``nargs="?"``) or None (no PLAN argument).
    """
    p.add_argument("domain", help="domain file, or a shipped domain name (see 'flexrr domains')")
    p.add_argument("problem", help="problem file (or a shipped problem's name)")
    if plan == "required":
        p.add_argument("plan", help="plan file: one '(action args) @modality' per line")
    elif plan == "optional":
        p.add_argument("plan", nargs="?", help="plan file (default: plan first with the built-in planner)")
    p.add_argument(
        "--state",
        help=state_help or "observed state (JSON) to simulate from instead of the initial state",
    )
    p.add_argument(
        "--strict", action="store_true", help="refuse a --state that lacks the problem's static facts"
    )
    if tolerance:
        p.add_argument(
            "--tolerance",
            type=cli_args.number(low=0),
            default=DEFAULT_TOLERANCE,
            help=f"tolerance of numeric comparisons (default {DEFAULT_TOLERANCE:g})",
        )


def load_task(
    domain_arg: str,
    problem_arg: str,
    state_arg: str | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    strict: bool = False,
) -> tuple[Task, State, str]:
    """Load and ground a domain and problem (:func:`flexrr.loading.load_task`) for a command.

    Returns the task, the state to start from, and the path the state came from;
    warnings (a state without the problem's static facts) go to stderr.
    """
    from flexrr import loading

    loaded = loading.load_task(domain_arg, problem_arg, state_arg, tolerance, strict)
    for warning in loaded.warnings:
        print(warning, file=sys.stderr)
    return loaded.task, loaded.state, loaded.source


def load_plan(task: Task, domain_arg: str, plan_arg: str) -> tuple[Plan, list[PlanLine], str]:
    from flexrr import loading

    plan, lines, path = loading.load_plan(task, domain_arg, plan_arg)
    return plan, list(lines), path


def out() -> Console:
    from rich.console import Console

    return Console(highlight=False, soft_wrap=True)


def write(text: str, output: str | None) -> None:
    """Write ``text`` to the file ``output`` (None or ``-``: standard output)."""
    if output is None or output == "-":
        sys.stdout.write(text)
        return
    try:
        Path(output).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot write {output}: {exc.strerror}") from None


def installed(extra: str, module: str) -> None:
    """Check that ``module`` of the ``[extra]`` install is there, without importing it, as :func:`need` does."""
    from flexrr.recon.backends.solvers import is_installed

    if not is_installed(module):
        raise MissingExtra(f"this needs the '{extra}' extra: pip install 'flexrr[{extra}]'")


def need_backend(backend: str) -> None:
    """The ReCon backends that run z3 or HiGHS need the ``[smt]`` or ``[milp]`` extra; the default ``auto`` neither.

    Only checked, not imported: the backend imports its solver when it first
    solves, inside the budget (see :mod:`flexrr.recon.backends.solvers`).
    """
    if backend in ("smt", "portfolio"):
        installed("smt", "z3")
    if backend in ("milp", "portfolio"):
        installed("milp", "highspy")


def need_acts() -> None:
    """ActS and its terrains need scipy and scikit-image (the ``[acts]`` extra)."""
    need("acts", "scipy.ndimage")
    need("acts", "skimage")


#: What a command needs after its work stops to print its answer and exit (the interpreter's shutdown
#: included): measured 10-20 ms after a ``--timeout 0.2`` on generated driverlog/rover n40 (``bench/budgets.py``).
ANSWER_RESERVE_S = 0.03


def command_deadline(timeout: float) -> Deadline:
    """The deadline of a command's work under ``--timeout``: the budget less the time to answer and exit.

    Started when the command starts, so that loading and grounding are
    inside it; the reserve is at most a tenth of the budget.
    """
    return Deadline.after(timeout - min(ANSWER_RESERVE_S, 0.1 * timeout))
