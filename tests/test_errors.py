"""Malformed inputs: every error is one ``file:line:column: message`` line on stderr, exit status 2.

Each case in :data:`CASES` is one bad file under ``tests/errors/<kind>/``; the
other inputs of the command are the small valid files of ``tests/errors/base/``.
A case names the file the error must be reported in (usually the case file
itself), the exact line and column, and a phrase of the message. A plan step
that reads a fluent the input leaves undefined is not bad input but a plan
that is not valid (exit 1): ``tests/invalid/`` and ``test_semantics.py``.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from flexrr.cli.main import main

ERRORS = Path(__file__).parent / "errors"
BASE = {
    "domain": ERRORS / "base" / "domain.pddl",
    "problem": ERRORS / "base" / "problem.pddl",
    "plan": ERRORS / "base" / "plan.plan",
    "state": ERRORS / "base" / "state.json",
}
ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src"
BENCHMARKS = ROOT.parent / "shared" / "benchmarks" / "trajectories"
if not BENCHMARKS.is_dir():  # CI lays shared/ beside the clone (as in conftest.py)
    BENCHMARKS = ROOT.parent.parent / "shared" / "benchmarks" / "trajectories"

Case = tuple[str, str, int, int, str] | tuple[str, str, int, int, str, dict[str, str]]

# (case file under tests/errors, kind of the file the error is reported in,
#  line, column, phrase the message contains[, other inputs replacing the base ones])
CASES: list[Case] = [
    # ---- domain files (with the base problem and plan)
    ("domain/bad_number.pddl", "domain", 16, 47, "'1.2.3' is not a number"),
    ("domain/bad_number_letters.pddl", "domain", 21, 33, "'12abc' is not a number"),
    ("domain/binary.pddl", "domain", 1, 24, "binary file"),
    ("domain/blank.pddl", "domain", 1, 1, "empty file"),
    ("domain/common_and_modality_effect.pddl", "domain", 15, 21, "which a common effect also changes"),
    ("domain/deep_nesting.pddl", "domain", 22, 986, "nested more than"),
    ("domain/duplicate_action.pddl", "domain", 18, 12, "action 'drive' is declared twice"),
    ("domain/duplicate_modality.pddl", "domain", 16, 8, "modality 'safe' is declared twice"),
    ("domain/duplicate_predicate.pddl", "domain", 6, 17, "predicate 'in' is declared twice"),
    ("domain/durative_action.pddl", "domain", 18, 4, "(':durative-action') are not supported"),
    ("domain/empty.pddl", "domain", 1, 1, "empty file"),
    ("domain/extra_paren.pddl", "domain", 21, 37, "closes nothing"),
    ("domain/extra_paren_middle.pddl", "domain", 6, 39, "this ')' closes the definition opened at 2:1"),
    ("domain/forall_precondition.pddl", "domain", 20, 18, "'forall') are not supported"),
    ("domain/function_arity.pddl", "domain", 14, 42, "function 'cost' takes 2 argument(s), got 1"),
    ("domain/function_type.pddl", "domain", 7, 36, "function type must be 'number', not 'object'"),
    ("domain/inline_block_no_modalities.pddl", "domain", 21, 12, "only allowed in an action that declares"),
    ("domain/inline_undeclared_modality.pddl", "domain", 17, 17, "unknown modality 'agile'"),
    ("domain/is_problem.pddl", "domain", 2, 1, "expected a domain, found a problem"),
    ("domain/missing.pddl", "domain", 1, 1, "no such file"),
    ("domain/modality_prop_effect.pddl", "domain", 15, 26, "modality 'safe' has a propositional effect"),
    ("domain/modality_prop_precondition.pddl", "domain", 16, 34, "'cruise' has propositional content"),
    ("domain/not_utf8.pddl", "domain", 2, 20, "not UTF-8"),
    ("domain/only_comments.pddl", "domain", 1, 1, "empty file"),
    ("domain/or_precondition.pddl", "domain", 20, 18, "'or' is not supported"),
    ("domain/out_of_range_number.pddl", "domain", 21, 33, "number '1e999' is out of range"),
    ("domain/predicate_arity.pddl", "domain", 11, 23, "predicate 'in' takes 2 argument(s), got 3"),
    ("domain/second_modality_precondition.pddl", "domain", 15, 13, "second :precondition in modality"),
    ("domain/syntax_error.pddl", "domain", 21, 4, "unexpected ':efect'"),
    ("domain/text_after_define.pddl", "domain", 22, 1, "unexpected 'end' after the end of the definition"),
    ("domain/type_mismatch.pddl", "domain", 11, 27, "'?from' of predicate 'in' has type site, expected"),
    ("domain/unclosed_paren.pddl", "domain", 5, 3, "'(' is never closed"),
    ("domain/unknown_function.pddl", "domain", 14, 31, "unknown function 'powr'"),
    ("domain/unknown_predicate.pddl", "domain", 11, 23, "unknown predicate 'inn'"),
    ("domain/unknown_predicate_effect.pddl", "domain", 12, 17, "unknown predicate 'at'"),
    ("domain/unknown_requirement.pddl", "domain", 3, 26, "unknown requirement ':fluentz'"),
    ("domain/unknown_type.pddl", "domain", 10, 17, "unknown type 'robott'"),
    ("domain/unknown_type_predicate.pddl", "domain", 6, 22, "unknown type 'place'"),
    ("domain/unknown_variable.pddl", "domain", 20, 25, "unknown variable '?where'"),
    ("domain/when_effect.pddl", "domain", 21, 12, "conditional effects ('when') are not supported"),
    # ---- problem files (with the base domain and plan)
    ("problem/bad_number.pddl", "problem", 9, 24, "'100x' is not a number"),
    ("problem/duplicate_object.pddl", "problem", 5, 13, "object 'a' is declared twice with different types"),
    ("problem/empty.pddl", "problem", 1, 1, "empty file"),
    (
        "problem/goal_undefined.pddl",
        "problem",
        11,
        3,
        "the goal reads (power r1)",
        {"plan": "base/empty.plan"},
    ),
    ("problem/goal_undefined_static.pddl", "problem", 12, 3, "reads (cost c a), which is undefined"),
    ("problem/goal_unknown_function.pddl", "problem", 13, 19, "unknown function 'energy'"),
    ("problem/init_arity.pddl", "problem", 7, 10, "predicate 'road' takes 2 argument(s), got 3"),
    ("problem/init_type_mismatch.pddl", "problem", 7, 18, "of predicate 'road' has type robot, expected"),
    ("problem/is_domain.pddl", "problem", 2, 1, "expected a problem, found a domain"),
    ("problem/negated_init.pddl", "problem", 8, 15, "unexpected '('"),
    ("problem/second_goal.pddl", "problem", 14, 10, "the problem has a second :goal section"),
    ("problem/undefined_static_fluent.pddl", "plan", 3, 1, "reads (cost b c), which is undefined"),
    ("problem/unknown_function_init.pddl", "problem", 10, 13, "unknown function 'price'"),
    ("problem/unknown_object_goal.pddl", "problem", 12, 19, "unknown object 'r2'"),
    ("problem/unknown_object_init.pddl", "problem", 8, 18, "unknown object 'd'"),
    ("problem/unknown_predicate_init.pddl", "problem", 7, 10, "unknown predicate 'path'"),
    ("problem/unknown_type.pddl", "problem", 4, 13, "unknown type 'rover'"),
    ("problem/wrong_domain.pddl", "problem", 3, 12, "problem is for domain 'zeno'"),
    # ---- plan files (with the base domain and problem)
    ("plan/action_arity.plan", "plan", 2, 1, "action 'drive' takes 3 argument(s), got 2"),
    ("plan/bad_at.plan", "plan", 2, 17, "'@' must be followed by a modality name"),
    ("plan/bad_at_double.plan", "plan", 2, 17, "'@safe' is not a valid modality name"),
    ("plan/bad_name.plan", "plan", 2, 13, "'2b' is not a valid name"),
    ("plan/binary.plan", "plan", 2, 1, "binary file"),
    ("plan/flattened_modality.plan", "plan", 2, 22, "is modality 'safe' of 'drive', not 'cruise'"),
    ("plan/ipc_prefix_bad.plan", "plan", 3, 4, "expected '('"),
    ("plan/missing.plan", "plan", 1, 1, "no such file"),
    ("plan/missing_modality.plan", "plan", 4, 1, "needs a modality"),
    ("plan/missing_paren.plan", "plan", 3, 1, "expected '(' to start a plan step"),
    ("plan/nested_paren.plan", "plan", 2, 8, "unexpected '(' inside a plan step"),
    ("plan/not_utf8.plan", "plan", 2, 14, "not UTF-8"),
    ("plan/step_then_step.plan", "plan", 2, 22, "unexpected '(recharge r1 b)' after the plan step"),
    ("plan/text_after_step.plan", "plan", 2, 22, "unexpected 'now' after the plan step"),
    ("plan/type_mismatch.plan", "plan", 2, 8, "object 'a' has type site"),
    ("plan/unclosed_paren.plan", "plan", 2, 1, "'(' is never closed"),
    ("plan/unknown_action.plan", "plan", 3, 2, "unknown action 'charge'"),
    ("plan/unknown_modality.plan", "plan", 2, 17, "unknown modality 'fast'"),
    ("plan/unknown_object.plan", "plan", 4, 13, "unknown object 'd'"),
    # ---- state files, given with --state (with the base domain, problem and plan)
    ("state/atom_not_string.json", "state", 2, 26, "is not a string"),
    ("state/atoms_not_list.json", "state", 2, 12, "'atoms' must be a list"),
    ("state/big_integer.json", "state", 4, 19, "not a number out of range"),
    ("state/boolean_value.json", "state", 4, 19, "must be a finite number or null"),
    ("state/control_chars.json", "state", 2, 26, "\"(ro\\nad a b)\": unknown predicate 'ro'"),
    ("state/deep_json.json", "state", 1, 510, "JSON nested too deeply"),
    ("state/duplicate_fluent.json", "state", 7, 5, "given twice"),
    ("state/duplicate_key.json", "state", 3, 3, "key 'atoms' is given twice (first at 2:3)"),
    ("state/empty.json", "state", 1, 1, "empty file"),
    ("state/fluent_arity.json", "state", 5, 5, "function 'cost' takes 2 argument(s), got 1"),
    ("state/missing.json", "state", 1, 1, "no such file"),
    ("state/non_numeric.json", "state", 4, 19, "must be a finite number or null"),
    ("state/not_ground.json", "state", 2, 13, "is not a ground atom"),
    ("state/not_object.json", "state", 1, 1, "a state is an object"),
    ("state/not_utf8.json", "state", 2, 21, "not UTF-8"),
    ("state/syntax.json", "state", 5, 5, "invalid JSON: Expecting ',' delimiter"),
    ("state/too_many_digits.json", "state", 4, 19, "invalid JSON: a number with far too many digits"),
    ("state/trailing_comma.json", "state", 7, 3, "invalid JSON"),
    ("state/unknown_fluent.json", "state", 4, 5, "unknown function 'energy'"),
    ("state/unknown_key.json", "state", 3, 3, "unknown key 'values'"),
    ("state/unknown_object.json", "state", 2, 13, "unknown object 'r9'"),
    ("state/unknown_predicate.json", "state", 2, 26, "unknown predicate 'path'"),
]


def _argv(case: Case) -> tuple[list[str], dict[str, Path]]:
    """The ``validate`` command line of a case, and the file of each kind it uses."""
    kind = case[0].split("/")[0]
    files = {k: v for k, v in BASE.items() if k != "state"}
    files[kind] = ERRORS / case[0]
    if len(case) > 5:
        files.update({k: ERRORS / v for k, v in case[5].items()})
    argv = ["validate", str(files["domain"]), str(files["problem"]), str(files["plan"])]
    if "state" in files:
        argv += ["--state", str(files["state"])]
    return argv, files


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def _check(case: Case, code: int, stdout: str, stderr: str) -> None:
    _, files = _argv(case)
    where, line, column, phrase = case[1], case[2], case[3], case[4]
    prefix = f"{files[where]}:{line}:{column}: "
    assert code == 2, f"exit status {code}, stderr {stderr!r}"
    assert stdout == ""
    assert stderr.endswith("\n") and stderr.count("\n") == 1, f"not exactly one line: {stderr!r}"
    assert stderr.startswith(prefix), f"expected {prefix!r}, got {stderr!r}"
    assert phrase in stderr[len(prefix) :], f"{phrase!r} not in {stderr!r}"
    assert "Traceback" not in stderr


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_error_is_located(case: Case) -> None:
    argv, _ = _argv(case)
    _check(case, *_run(argv))


SUBPROCESS_CASES = [
    "domain/deep_nesting.pddl",
    "domain/binary.pddl",
    "domain/unclosed_paren.pddl",
    "domain/function_type.pddl",
    "domain/forall_precondition.pddl",
    "problem/goal_undefined.pddl",
    "plan/unknown_object.plan",
    "plan/missing.plan",
    "state/syntax.json",
    "state/deep_json.json",
    "state/too_many_digits.json",
    "state/control_chars.json",
]


@pytest.mark.parametrize("name", SUBPROCESS_CASES)
def test_no_traceback_from_a_real_process(name: str) -> None:
    """The installed entry point, run as a process: nothing but the located line reaches stderr."""
    case = next(c for c in CASES if c[0] == name)
    argv, _ = _argv(case)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(
        [sys.executable, "-m", "flexrr.cli.main", *argv],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    _check(case, proc.returncode, proc.stdout, proc.stderr)


def test_corpus_is_large_and_complete() -> None:
    """At least 40 cases, and every file of the corpus has its row in the table."""
    assert len(CASES) >= 40
    names = [c[0] for c in CASES]
    assert len(names) == len(set(names))
    on_disk = {
        f"{p.parent.name}/{p.name}"
        for kind in ("domain", "problem", "plan", "state")
        for p in (ERRORS / kind).iterdir()
    }
    missing_files = {n for n in names if n.endswith(("missing.pddl", "missing.plan", "missing.json"))}
    assert on_disk == set(names) - missing_files
    assert not any((ERRORS / n).exists() for n in missing_files)


@pytest.mark.parametrize(
    "domain",
    [ERRORS / "base" / "domain.pddl", ERRORS / "base" / "domain_inline.pddl"],
    ids=["canonical", "inline"],
)
@pytest.mark.parametrize("state", [None, ERRORS / "base" / "state.json"], ids=["init", "state"])
def test_base_inputs_are_valid(domain: Path, state: Path | None) -> None:
    argv = ["validate", str(domain), str(BASE["problem"]), str(BASE["plan"])]
    if state is not None:
        argv += ["--state", str(state)]
    code, _, err = _run(argv)
    assert (code, err) == (0, "")


def _benchmark_inputs() -> list[tuple[Path, Path, Path]]:
    out = []
    for folder in sorted(BENCHMARKS.glob("*")):
        problems = sorted(folder.glob("pfile*.pddl"))
        if (folder / "domain.pddl").is_file() and problems:
            out.append((folder / "domain.pddl", problems[0], problems[0].with_suffix(".solution")))
    return out


@pytest.mark.skipif(not BENCHMARKS.is_dir(), reason="shared benchmarks not available")
def test_zenotravel_pfile1_is_valid() -> None:
    folder = BENCHMARKS / "zenotravel"
    code, _, err = _run(
        [
            "validate",
            str(folder / "domain.pddl"),
            str(folder / "pfile1.pddl"),
            str(folder / "pfile1.solution"),
        ]
    )
    assert (code, err) == (0, "")


@pytest.mark.skipif(not BENCHMARKS.is_dir(), reason="shared benchmarks not available")
@pytest.mark.parametrize(
    "domain, problem, plan", _benchmark_inputs(), ids=[d.parent.name for d, _, _ in _benchmark_inputs()]
)
def test_valid_benchmark_inputs_are_not_bad_input(domain: Path, problem: Path, plan: Path) -> None:
    code, _, err = _run(["validate", str(domain), str(problem), str(plan)])
    assert code != 2, err
    assert code == 0, err
