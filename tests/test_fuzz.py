"""Fuzzing the command line (seeded, about a minute): mutated inputs never get past a clear answer.

Every class of input of :mod:`fuzzing` — mutated domains, problems, plans,
states, event scripts, noise specifications and numeric flags — is drawn by
hypothesis (derandomized: the same cases every run) and run through
``flexrr.cli.main.main``. The property: exit 0/1 with a well-formed answer
(strict JSON under ``--json``), or exit 2 with one line (and a JSON error
object under ``--json``); never an exception, a hang or another exit code;
a domain and a problem that load round-trip through flatten and compact.
``bench/fuzz.py`` runs the same property on 10,000 inputs.
"""

from __future__ import annotations

import random
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzzing import CLASSES, answer_problem, check, describe, make_case, run

#: Examples per class: 7 classes × 50 = 350 cases, 15-60 s on a loaded two-core machine.
EXAMPLES = 50


@pytest.mark.parametrize("kind", CLASSES)
@settings(
    max_examples=EXAMPLES,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(seed=st.integers(0, 2**32))
def test_mutated_inputs_get_a_clear_answer(kind: str, seed: int) -> None:
    case = make_case(random.Random(seed), kind)
    with tempfile.TemporaryDirectory() as tmp:
        wrong = check(case, Path(tmp), timeout_s=60)
    assert wrong is None, f"{wrong}\n{describe(case)}"


@pytest.mark.parametrize(
    "answer, expected",
    [
        ((0, '{"a": 1}\n', ""), None),
        ((0, '{"a": Infinity}\n', ""), "not strict JSON"),
        ((2, '{"error": {"file": null}}\n', "flexrr: error: bad\n"), None),
        ((2, "", "flexrr: error: bad\nmore\n"), "one-line"),
        ((2, "", "flexrr: error: bad\n"), "not JSON"),
        (("ValueError: x", "", ""), "no exit status"),
        ((3, "", ""), "exit status 3"),
        (("hang", "", ""), "no exit status: hang"),
    ],
)
def test_the_property_catches_what_it_must(answer: tuple[int | str, str, str], expected: str | None) -> None:
    """The checker itself: a non-JSON token, a second line, an exception or a hang break the property."""
    wrong = answer_problem(["validate", "--json"], *answer)
    assert wrong is None if expected is None else (wrong is not None and expected in wrong), wrong


def test_a_hang_is_stopped(monkeypatch: pytest.MonkeyPatch) -> None:
    """The per-case guard: a run past its time is reported as a hang, not waited for."""
    import time

    import fuzzing

    def forever(argv: list[str]) -> int:
        time.sleep(60)
        return 0

    monkeypatch.setattr(fuzzing, "main", forever)
    t0 = time.perf_counter()
    assert run(["validate"], timeout_s=1)[0] == "hang" and time.perf_counter() - t0 < 10
