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
import json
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
    ("domain/forall_rebinds_variable.pddl", "domain", 20, 27, "variable '?s' of forall is already bound"),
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
    (
        "domain/or_in_modality.pddl",
        "domain",
        16,
        29,
        "modality 'cruise' has a disjunctive or quantified condition",
    ),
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
    (
        "domain/when_in_modality.pddl",
        "domain",
        17,
        23,
        "conditional effect ('when') inside modality 'cruise'",
    ),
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
    ("problem/unknown_object_goal.pddl", "problem", 12, 19, "unknown object 'r2'"),
    ("problem/unknown_object_init.pddl", "problem", 8, 18, "unknown object 'd'"),
    ("problem/unknown_predicate_init.pddl", "problem", 7, 10, "unknown predicate 'path'"),
    ("problem/unknown_type.pddl", "problem", 4, 13, "unknown type 'rover'"),
    ("problem/wrong_domain.pddl", "problem", 4, 13, "unknown type 'aircraft'"),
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
    "domain/forall_rebinds_variable.pddl",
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


# ---------------------------------------------------------------- every input checked at the edge (issue 16)

ROVER = ROOT / "src" / "flexrr" / "domains" / "rover"
TOY = [str(BASE["domain"]), str(BASE["problem"]), str(BASE["plan"])]

EVENT_CASES = [
    ("huge_int.events.json", 2, 11, "value of (power r1) must be a finite number"),
    ("many_digits.events.json", 2, 25, "a number with far too many digits"),
    ("nan.events.json", 2, 25, "NaN is not a number JSON allows"),
    ("infinity.events.json", 2, 28, "-Infinity is not a number JSON allows"),
    ("unknown_object.events.json", 2, 11, "unknown object 'r9' in (power r9)"),
    ("wrong_type.events.json", 2, 11, "object 'a' has type site, expected robot in (power a)"),
]


@pytest.mark.parametrize("name, line, column, phrase", EVENT_CASES, ids=[c[0] for c in EVENT_CASES])
def test_events_are_checked(name: str, line: int, column: int, phrase: str) -> None:
    """10**400, 5000 digits, NaN, ±Infinity and names that are not fluents of the task: exit 2, located."""
    path = ERRORS / "events" / name
    code, out, err = _run(["run", *TOY, "--events", str(path)])
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith(f"{path}:{line}:{column}: ") and phrase in err


def _one_line_usage_error(code: int, err: str, phrase: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err
    assert phrase in err.splitlines()[-1], err


@pytest.mark.parametrize("value", ["-1", "nan", "inf", "-inf"])
@pytest.mark.parametrize("flag", ["--alpha", "--gamma", "--theta"])
def test_stability_costs_are_finite_and_non_negative(flag: str, value: str) -> None:
    code, _, err = _run(
        ["stability", str(ROVER / "fig6-2.plan"), str(ROVER / "fig6-2.plan"), f"{flag}={value}"]
    )
    _one_line_usage_error(code, err, f"argument {flag}")


@pytest.mark.parametrize("value", ["-1", "inf", "nan"])
@pytest.mark.parametrize("command", ["validate", "kernel"])
def test_tolerance_is_finite_and_non_negative(command: str, value: str) -> None:
    code, _, err = _run([command, *TOY, f"--tolerance={value}"])
    _one_line_usage_error(code, err, "argument --tolerance")


def test_a_state_at_1e308_does_not_overflow_the_kernel_notation(tmp_path: Path) -> None:
    state = json.loads((ROVER / "scenario1.json").read_text())
    state["fluents"]["(power r1)"] = 1e308
    path = tmp_path / "big.json"
    path.write_text(json.dumps(state))
    argv = ["kernel", "rover", "fig6-2", "fig6-2", "--state", str(path), "--step", "3"]
    code, out, err = _run(argv)
    assert code in (0, 1) and err == "" and "K^3" in out
    code, out, err = _run([*argv, "--json"])
    assert code in (0, 1) and err == ""
    json.loads(out, parse_constant=lambda token: pytest.fail(f"non-JSON {token}"))


@pytest.mark.parametrize(
    "spec, phrase",
    [
        ("fule:gauss:0.1", "no function 'fule'"),
        ("(power r9):gauss:0.5", "(power r9) is not a fluent"),
        ("drivee/power:gauss:0.1", "no action 'drivee'"),
        ("power:gauss:1e999", "out of range"),
        ("power:gauss:1e308", "out of range"),
    ],
)
def test_noise_must_name_something_in_the_task(spec: str, phrase: str) -> None:
    code, out, err = _run(["run", "rover", "fig6-2", "fig6-2", "--noise", spec])
    assert (code, out) == (2, "") and err.count("\n") == 1 and phrase in err, err


def test_reconfigure_at_a_later_step_needs_the_observed_state() -> None:
    code, _, err = _run(["reconfigure", "rover", "fig6-2", "fig6-2", "--step", "1"])
    assert code == 2 and "--step 1 needs --state" in err


def test_a_state_without_static_facts_warns_and_strict_refuses(tmp_path: Path) -> None:
    state = json.loads(BASE["state"].read_text())
    state["atoms"] = ["(in r1 a)"]  # the roads are gone
    path = tmp_path / "nostatic.json"
    path.write_text(json.dumps(state))
    code, _, err = _run(["validate", *TOY, "--state", str(path)])
    assert code == 1 and err.startswith(f"{path}: warning: the state lacks 2 static fact(s)")
    assert "(road a b), (road b c)" in err
    code, out, err = _run(["validate", *TOY, "--state", str(path), "--strict", "--json"])
    assert code == 2 and err.startswith(f"{path}:1:1: the state lacks 2 static fact(s)")
    assert json.loads(out)["error"]["file"] == str(path)
    code, _, err = _run(["validate", *TOY, "--state", str(BASE["state"]), "--strict"])
    assert (code, err) == (0, "")


def test_a_huge_identifier_is_cut_in_the_message(tmp_path: Path) -> None:
    plan = tmp_path / "long.plan"
    plan.write_text("(" + "x" * 1_000_000 + " r1 a b)\n")
    code, _, err = _run(["validate", str(BASE["domain"]), str(BASE["problem"]), str(plan)])
    assert code == 2 and err.count("\n") == 1 and len(err) < 500, len(err)
    assert "x" * 70 in err and "…" in err and "x" * 81 not in err


def test_input_errors_under_json_are_an_object_on_stdout() -> None:
    case = next(c for c in CASES if c[0] == "plan/unknown_action.plan")
    argv, files = _argv(case)
    code, out, err = _run([*argv, "--json"])
    assert code == 2 and err.startswith(f"{files['plan']}:3:2: ")
    assert json.loads(out) == {
        "error": {
            "file": str(files["plan"]),
            "line": 3,
            "column": 2,
            "message": json.loads(out)["error"]["message"],
        }
    }
    assert "unknown action 'charge'" in json.loads(out)["error"]["message"]
    code, out, err = _run(["validate", *TOY, "--from-step", "9", "--json"])  # a usage error: no location
    error = json.loads(out)["error"]
    assert (
        code == 2 and error["file"] is None and error["line"] is None and "--from-step 9" in error["message"]
    )
    code, out, _ = _run(["validate", *TOY, "--tolerance", "nan", "--json"])  # argparse's own errors too
    assert code == 2 and "--tolerance" in json.loads(out)["error"]["message"]


def test_unknown_names_list_the_shipped_ones() -> None:
    code, _, err = _run(["validate", "rovers", "fig6-2", "fig6-2"])
    assert code == 2 and "no shipped domain 'rovers'" in err
    assert "driverlog, rover, rover-acts, zenotravel" in err and "a path to a domain file is accepted" in err
    code, _, err = _run(["validate", "rover", "fig6-3", "fig6-2"])
    assert code == 2 and "no problem 'fig6-3' shipped with rover" in err and "fig6-2" in err
    code, _, err = _run(["run", "rover", "fig6-2", "fig6-2", "--events", "scenario9"])
    assert code == 2 and "demo, scenario1, scenario2" in err


def test_a_folder_does_not_hide_a_shipped_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    for name in ("rover", "fig6-2", "scenario1"):
        (tmp_path / name).mkdir()
    code, _, err = _run(["validate", "rover", "fig6-2", "fig6-2", "--state", "scenario1", "--from-step", "1"])
    assert code == 1 and err == ""
    code, _, err = _run(["validate", "./rover", "fig6-2", "fig6-2"])  # written as a path: taken as one
    assert code == 2 and "rover:1:1: is a directory" in err


def test_demo_runs_again_from_its_own_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert _run(["demo", "--out", "demo"])[0] == 0
    code, _, err = _run(["demo", "--out", "demo"])
    assert code == 0 and err == "" and (tmp_path / "demo" / "report.html").is_file()


def test_version() -> None:
    import flexrr

    assert _run(["--version"]) == (0, f"flexrr {flexrr.__version__}\n", "")


def test_a_flag_typo_gets_the_subcommands_usage_and_a_suggestion() -> None:
    code, _, text = _run(["validate", *TOY, "--jsn"])
    assert code == 2
    assert text.startswith("usage: flexrr validate ") and "--jsn (did you mean --json?)" in text


def test_reasons_say_what_happened(tmp_path: Path) -> None:
    """Proven unsolvable is not 'no repair within the budget'."""
    events = tmp_path / "stuck.events.json"
    events.write_text('[{"after_step": 1, "delete": ["(road b c)", "(road a b)"]}]')
    code, out, _ = _run(["run", "rover", "fig6-2", "fig6-2", "--events", str(events), "--json"])
    assert code == 1
    assert json.loads(out)["reason"] == "the replanner proved the goal unreachable from the observed state"
    code, out, _ = _run(
        ["run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-9", "--config", "flex-r", "--json"]
    )
    assert code == 1 and json.loads(out)["reason"] == "ReCon proved that no reconfiguration exists"


@pytest.mark.parametrize("backend", ["auto", "search", "milp", "smt", "portfolio"])
def test_recon_names_the_step_condition_that_fails(backend: str) -> None:
    argv = ["reconfigure", "zenotravel", "fig6-7", "fig6-7", "--state", "fig6-9", "--step", "3", "--json"]
    code, out, _ = _run([*argv, "--backend", backend])
    doc = json.loads(out)
    assert code == 1 and doc["answer"] == "infeasible"
    assert "step 5 @zoom: (>= (fuel f1) (* (distance a2 a3) (zoom-burn f1)))" in doc["conflict"], doc
    assert not any(c.startswith("goal:") for c in doc["conflict"])


def test_generate_says_the_plan_is_partially_valid_by_design(tmp_path: Path) -> None:
    code, out, _ = _run(["generate", "rover", "--size", "8", "--seed", "1", "-o", str(tmp_path)])
    assert code == 0 and "by design the plan is partially valid" in out and "flexrr reconfigure rover" in out
    plan = tmp_path / "rover-n8-s1.plan"
    code, out, _ = _run(["validate", "rover", str(plan.with_suffix(".pddl")), str(plan)])
    assert code == 1 and "partially-valid" in out


def test_bench_output_names_no_tracker_issue() -> None:
    from flexrr.experiment.campaign import summarize

    doc = summarize("competence", [], 1.0)
    assert "issue" not in json.dumps(doc.as_json())


def test_a_problem_naming_another_domain_is_read_with_a_warning(tmp_path: Path) -> None:
    """The planners of the field read it (IPC-2023 fo-sailing p19 says 'sailing-ln' for 'sailing_ln')."""
    path = tmp_path / "renamed.pddl"
    path.write_text(BASE["problem"].read_text().replace("(:domain rovers)", "(:domain rovers-2)"))
    code, _, err = _run(["validate", str(BASE["domain"]), str(path), str(BASE["plan"])])
    assert code == 0, err
    assert f"{path}:3:12: warning: problem is for domain 'rovers-2', but the domain is 'rovers'" in err
