"""Mutated inputs for the CLI and the property every answer must have (tests/test_fuzz.py, bench/fuzz.py).

A *case* is one ``flexrr`` command line whose files are valid inputs with a
few random mutations: text edits (spans deleted, duplicated or cut short,
brackets and keywords inserted, names swapped or made 200 characters long,
numbers replaced by ``nan``, ``1e308``, ``-1e400`` or a 5000-digit integer) or,
for JSON, edits of the document (values made NaN, ±Infinity, huge, strings or
lists; names of unknown fluents, objects and predicates). Noise specifications
and numeric flags are drawn from a small grammar with the same extremes.

:func:`check` runs a case through the in-process entry point
:func:`flexrr.cli.main.main` and says what is wrong with the answer, if
anything: the property is exit 0/1 with a well-formed result (for ``--json``:
one strict JSON document), or exit 2 with a one-line message (``--json``: an
``{"error": ...}`` object on stdout too) — never an exception, a hang or
another exit code. A domain (and problem) that loads must also round-trip
through the writers, flatten and compact.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import random
import re
import signal
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from flexrr.cli.main import main
from flexrr.domains import root

BASE = Path(__file__).parent / "errors" / "base"
ROVER = root() / "rover"


@dataclass(frozen=True)
class Bundle:
    """A valid domain, problem, plan, state and events file, the seeds of the mutations."""

    name: str
    domain: str
    problem: str
    plan: str
    state: str
    events: str
    steps: int


def _read(path: Path) -> str:
    return path.read_text(encoding="utf-8")


BUNDLES = (
    Bundle(
        "toy",
        _read(BASE / "domain.pddl"),
        _read(BASE / "problem.pddl"),
        _read(BASE / "plan.plan"),
        _read(BASE / "state.json"),
        '[{"after_step": 1, "set": {"(power r1)": 40}, "change": {"(cost b c)": 1}, '
        '"add": ["(road a c)"], "delete": ["(road b c)"]}]',
        3,
    ),
    Bundle(
        "rover",
        _read(ROVER / "domain.pddl"),
        _read(ROVER / "fig6-2.pddl"),
        _read(ROVER / "fig6-2.plan"),
        _read(ROVER / "scenario1.json"),
        _read(ROVER / "scenario1.events.json"),
        5,
    ),
)

#: The classes of input a case mutates, and how often each is drawn.
CLASSES = ("domain", "problem", "plan", "state", "events", "noise", "numbers")

EXTREME_NUMBERS = (
    "nan",
    "NaN",
    "inf",
    "-inf",
    "Infinity",
    "-Infinity",
    "1e308",
    "-1e308",
    "1e400",
    "-1e400",
    "1e-320",
    "0",
    "-0",
    "-1",
    "9" * 5000,
    str(10**400),
    "1.2.3",
    "0x10",
    "1_000",
    "",
)
TOKENS = (
    "(",
    ")",
    "((",
    "))",
    "-",
    "?x",
    "?r",
    ":effect",
    ":precondition",
    ":parameters",
    ":modalities",
    "(and",
    "(not",
    "(or",
    "(increase",
    "(scale-down",
    "(assign",
    "@",
    "@safe",
    ";",
    "\n",
    "\x00",
    "é",
    "\u202e",
    "a" * 200,
    "r9",
    "(= (power r1) 1e308)",
    "(>= (power r1) nan)",
    "(:action x :parameters () :effect (and))",
    "0:",
    "(drive r1 a b)",
    "@cruise",
)
_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?")
_NAME = re.compile(r"[a-z][a-z0-9_\-]*")


def _span(rng: random.Random, text: str) -> tuple[int, int]:
    if not text:
        return 0, 0
    i = rng.randrange(len(text))
    return i, min(len(text), i + rng.choice((1, 2, 5, 20, 80)))


def _replace_match(rng: random.Random, text: str, pattern: re.Pattern[str], new: str) -> str:
    found = list(pattern.finditer(text))
    if not found:
        return text + new
    m = rng.choice(found)
    return text[: m.start()] + new + text[m.end() :]


def _plausible(rng: random.Random, number: float) -> float:
    return rng.choice((number * rng.uniform(0.0, 2.0), -number, number + rng.uniform(-50, 50), 0.0))


def mild_text(rng: random.Random, text: str) -> str:
    """``text`` with one to three numbers changed to other plausible numbers (the structure kept)."""
    for _ in range(rng.choice((1, 2, 3))):
        found = list(_NUMBER.finditer(text))
        if not found:
            return text
        m = rng.choice(found)
        new = f"{_plausible(rng, float(m.group(0))):.4g}".replace("e+", "e")
        text = text[: m.start()] + new + text[m.end() :]
    return text


def mutate_text(rng: random.Random, text: str) -> str:
    """``text`` with one to three random edits (one time in three: plausible numbers only)."""
    if rng.random() < 1 / 3:
        return mild_text(rng, text)
    for _ in range(rng.choice((1, 1, 2, 3))):
        kind = rng.randrange(8)
        i, j = _span(rng, text)
        if kind == 0:
            text = text[:i] + text[j:]
        elif kind == 1:
            text = text[:j] + text[i:j] + text[j:]
        elif kind == 2:
            text = text[:i] + rng.choice(TOKENS) + text[i:]
        elif kind == 3:
            text = _replace_match(rng, text, _NUMBER, rng.choice(EXTREME_NUMBERS))
        elif kind == 4:
            names = _NAME.findall(text) or ["x"]
            text = _replace_match(rng, text, _NAME, rng.choice([*names, "a" * 200, "zz"]))
        elif kind == 5:
            text = text[: rng.randrange(len(text) + 1)]
        elif kind == 6:
            lines = text.split("\n")
            a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
            lines[a], lines[b] = lines[b], lines[a]
            text = "\n".join(lines)
        else:
            text = text[:i] + text[i:j].upper() + text[j:]
    return text


_JSON_VALUES: tuple[object, ...] = (
    float("nan"),
    float("inf"),
    float("-inf"),
    1e308,
    -1e308,
    10**400,
    -(10**30),
    0,
    -1,
    True,
    None,
    "12",
    [1],
    {"a": 1},
)
_JSON_NAMES = (
    "(power r9)",
    "(energy r1)",
    "(in r1 zz)",
    "(road a)",
    "power",
    "(" + "a" * 200 + ")",
    "",
    "()",
)


def _value(rng: random.Random, pool: tuple[object, ...] = _JSON_VALUES) -> object:
    return copy.deepcopy(rng.choice(pool))  # a fresh list or dict: no document shares (or nests) one


def _mutate_json_value(rng: random.Random, doc: object) -> object:
    if isinstance(doc, dict) and doc:
        key = rng.choice(list(doc))
        choice = rng.randrange(4)
        if choice == 0:
            doc[key] = _value(rng)
        elif choice == 1:
            doc[rng.choice(_JSON_NAMES)] = doc.pop(key)
        elif choice == 2:
            doc[rng.choice((*_JSON_NAMES, "after_step", "values"))] = _value(rng)
        else:
            doc[key] = _mutate_json_value(rng, doc[key])
    elif isinstance(doc, list) and doc:
        k = rng.randrange(len(doc))
        if rng.random() < 0.5:
            doc[k] = _mutate_json_value(rng, doc[k])
        else:
            doc[k] = _value(rng, (*_JSON_NAMES, *_JSON_VALUES))
    else:
        return _value(rng)
    return doc


def mutate_json(rng: random.Random, text: str) -> str:
    """A JSON document with one or two structural edits, or (one time in four) text edits."""
    if rng.random() < 0.25:
        return mutate_text(rng, text)
    if rng.random() < 1 / 3:
        return mild_text(rng, text)
    doc = json.loads(text)
    for _ in range(rng.choice((1, 2))):
        doc = _mutate_json_value(rng, doc)
    return json.dumps(doc)  # NaN and Infinity written as JS tokens: the readers must refuse them


def noise_spec(rng: random.Random) -> str:
    """A ``--noise`` value from a grammar of right and wrong parts."""
    targets = ("power", "time", "memory", "fule", "(power r1)", "(power r9)", "(time)", "a" * 200, "cost", "")
    actions = ("", "", "drive/", "tp/", "nope/", "recharge/")
    dists = ("gauss", "uniform", "gauss+", "uniform+", "poisson", "")
    levels = ("0.1", "0", "1e999", "nan", "-1", "0.05", "1e308", "9" * 400, "")
    if rng.random() < 0.5:  # right parts only: the noisy run itself is fuzzed
        targets, actions, dists = ("power", "time", "(power r1)", "cost"), ("", "drive/"), dists[:4]
        levels = ("0.1", "0", "0.05", "0.5", "2", "30")
    rules = [
        f"{rng.choice(actions)}{rng.choice(targets)}:{rng.choice(dists)}:{rng.choice(levels)}"
        for _ in range(rng.choice((1, 1, 2, 3)))
    ]
    return ",".join(rules)


def number_flags(rng: random.Random) -> list[str]:
    """A command line with one numeric flag set to a drawn value."""
    value = rng.choice((*EXTREME_NUMBERS[:16], "0.5", "3", "1e-9"))
    command = rng.randrange(5)
    if command == 0:
        flag = rng.choice(("--alpha", "--gamma", "--theta"))
        plan = str(ROVER / "fig6-2.plan")
        return ["stability", plan, str(ROVER / "scenario2-replan.plan"), f"{flag}={value}", "--json"]
    if command == 1:
        return ["validate", "rover", "fig6-2", "fig6-2", f"--tolerance={value}", "--json"]
    if command == 2:
        return ["kernel", "rover", "fig6-2", "fig6-2", f"--tolerance={value}"]
    if command == 3:
        return ["run", "rover", "fig6-2", "fig6-2", f"--reserve={value}", "--json"]
    return ["generate", "rover", "--size", "4", f"--tightness={value}", "--json", "-o", "{dir}"]


@dataclass(frozen=True)
class Case:
    """One command line; ``files`` are written into a folder first and ``{dir}`` names that folder."""

    kind: str
    argv: tuple[str, ...]
    files: tuple[tuple[str, str], ...] = ()


def make_case(rng: random.Random, kind: str | None = None) -> Case:
    """A random case of ``kind`` (one of :data:`CLASSES`; drawn when None)."""
    kind = kind or rng.choice(CLASSES)
    b = rng.choice(BUNDLES)
    files = {"d.pddl": b.domain, "p.pddl": b.problem, "x.plan": b.plan, "s.json": b.state, "e.json": b.events}
    js = ["--json"] if rng.random() < 0.5 else []
    paths = ["{dir}/d.pddl", "{dir}/p.pddl", "{dir}/x.plan"]
    step = str(rng.randrange(b.steps + 1))
    budgets = ["--recon-budget", "2", "--replan-budget", "2"]
    if kind == "numbers":
        return Case(kind, tuple(number_flags(rng)))
    if kind == "noise":
        argv = ["run", *paths, "--noise", noise_spec(rng), "--seed", str(rng.randrange(5)), *budgets, *js]
        return Case(kind, tuple(argv), tuple(files.items()))
    name = {"domain": "d.pddl", "problem": "p.pddl", "plan": "x.plan", "state": "s.json", "events": "e.json"}
    key = name[kind]
    mutate = mutate_json if key.endswith(".json") else mutate_text
    files[key] = mutate(rng, files[key])
    if kind == "events":
        argv = ["run", *paths, "--events", "{dir}/e.json", *budgets, *js]
    elif kind == "state":
        command = rng.choice(("validate", "kernel", "reconfigure"))
        where = {"validate": "--from-step", "kernel": "--step", "reconfigure": "--step"}[command]
        argv = [command, *paths, "--state", "{dir}/s.json", where, step, *js]
        argv += ["--timeout", "2"] if command == "reconfigure" else []
    else:
        command = rng.choice(("validate", "validate", "kernel", "reconfigure", "flatten", "plan"))
        if command in ("flatten", "compact"):
            argv = [rng.choice(("flatten", "compact")), paths[0]]
        elif command == "plan":
            argv = ["plan", *paths[:2], "--timeout", "2", "--quiet", *js]
        else:
            argv = [command, *paths, *js] + (["--timeout", "2"] if command == "reconfigure" else [])
    return Case(kind, tuple(argv), tuple(files.items()))


def cases(seed: int, count: int) -> Iterator[Case]:
    rng = random.Random(seed)
    for _ in range(count):
        yield make_case(rng)


# ---------------------------------------------------------------- the property


class _Hang(Exception):
    pass


def _alarm(signum: int, frame: object) -> None:
    raise _Hang


def _strict_json(text: str) -> object:
    def refuse(token: str) -> object:
        raise ValueError(f"non-JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def run(argv: list[str], timeout_s: int = 30) -> tuple[int | str, str, str]:
    """``main(argv)`` in-process: (exit code or ``'hang'``/an exception's name, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout_s)
    code: int | str
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
    except _Hang:
        code = "hang"
    except SystemExit as exc:  # argparse: usage errors (2), --version and --help (0)
        code = exc.code if isinstance(exc.code, int) else 2
    except BaseException as exc:
        code = f"{type(exc).__name__}: {exc}"[:300]
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return code, out.getvalue(), err.getvalue()


def answer_problem(argv: list[str], code: int | str, stdout: str, stderr: str) -> str | None:
    """What is wrong with this answer to ``argv``; None when it has the property."""
    if not isinstance(code, int):
        return f"no exit status: {code}"
    if code not in (0, 1, 2):
        return f"exit status {code}"
    if "Traceback" in stderr:
        return "a traceback"
    as_json = "--json" in argv
    if code == 2:
        lines = [ln for ln in stderr.splitlines() if ": warning: " not in ln]
        if lines and lines[0].startswith("usage:"):
            lines = [ln for ln in lines if "error:" in ln]
        if len(lines) != 1 or not lines[0].strip():
            return f"exit 2 without a one-line message: {stderr[:300]!r}"
        if len(lines[0]) > 2000:
            return f"a message of {len(lines[0])} characters"
        if as_json:
            try:
                doc = _strict_json(stdout)
            except ValueError:
                return f"--json error that is not JSON: {stdout[:300]!r}"
            if not isinstance(doc, dict) or set(doc) != {"error"}:
                return f"--json error without the error object: {stdout[:300]!r}"
        return None
    if as_json and argv[0] != "flatten":
        try:
            _strict_json(stdout)
        except ValueError as exc:
            return f"exit {code} with --json output that is not strict JSON ({exc}): {stdout[:200]!r}"
    elif not stdout.strip():
        return f"exit {code} and nothing on stdout"
    return None


def round_trip_problem(folder: Path) -> str | None:
    """For a domain (and problem) that loads: the writers, flatten and compact give them back exactly."""
    from flexrr.errors import FlexrrError
    from flexrr.lang.flatten import compact, flatten
    from flexrr.lang.load import domain_from_text, load_domain, load_problem, problem_from_text
    from flexrr.lang.write import write_mma_domain, write_pddl_domain, write_problem

    try:
        domain = load_domain(folder / "d.pddl")
    except (FlexrrError, RecursionError):
        return None
    if domain_from_text(write_mma_domain(domain), "mma.pddl") != domain:
        return "the MMA writer does not round-trip the domain"
    try:
        flat, _ = flatten(domain)
    except ValueError:
        return None  # flatten refuses it (a name clash): the CLI says so with exit 2
    text = write_pddl_domain(flat)
    if domain_from_text(text, "flat.pddl") != flat:
        return "the PDDL writer does not round-trip the flattened domain"
    if write_pddl_domain(flatten(compact(flat))[0]) != text:
        return "flatten(compact(flat)) is not flat"
    try:
        problem = load_problem(folder / "p.pddl", domain)
    except (FlexrrError, RecursionError):
        return None
    if problem_from_text(write_problem(problem), domain, "p.pddl") != problem:
        return "the problem writer does not round-trip the problem"
    return None


def check(case: Case, folder: Path, timeout_s: int = 30) -> str | None:
    """Write the case's files into ``folder``, run it, and say what breaks the property (None: nothing)."""
    for name, text in case.files:
        (folder / name).write_text(text, encoding="utf-8", errors="surrogatepass")
    argv = [a.replace("{dir}", str(folder)) for a in case.argv]
    code, stdout, stderr = run(argv, timeout_s)
    wrong = answer_problem(argv, code, stdout, stderr)
    if wrong is None and case.kind in ("domain", "problem"):
        wrong = round_trip_problem(folder)
    return wrong


def describe(case: Case) -> str:
    return f"{case.kind}: flexrr {' '.join(case.argv)[:300]}"


def main_loop(count: int, seed: int, folder: Path, report: Callable[[Case, str], None]) -> dict[str, int]:
    """Run ``count`` cases from ``seed``; ``report`` gets every failure; returns the count per class."""
    per_class = dict.fromkeys(CLASSES, 0)
    for case in cases(seed, count):
        per_class[case.kind] += 1
        wrong = check(case, folder)
        if wrong is not None:
            report(case, wrong)
    return per_class


if __name__ == "__main__":  # pragma: no cover - a quick look: python tests/fuzzing.py
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        print(main_loop(int(sys.argv[1]) if len(sys.argv) > 1 else 100, 0, Path(tmp), print))
