"""The ActS knowledge-base format: the shipped rover file, and bad input located at file:line:col."""

from __future__ import annotations

from pathlib import Path

import pytest

from flexrr.acts.acts import speed_of
from flexrr.acts.knowledge import Direction, Quality, load_knowledge, parse_knowledge
from flexrr.errors import InputError

GOOD = """\
constant W1 = 5
constant N = 3
constant W = 4
status pitch nominal [-10, 10] border [-20, 20]
status roll nominal [-10, 10] border [-20, 20]
action drive {
  modality safe speed 0.5
  modality cruise speed 1
  modality agile speed 2
  rule abs(d(roll)) > 3 -> severe-hazard[pitch, roll]
  rule abs(d(roll)) > 1 and abs(d(roll)) <= 3 -> medium-hazard[pitch, roll]
  rule not (abs(d(roll)) > 1) -> no-hazard[pitch, roll]
  rule attitude(roll, [t-2, t]) in {nominal, border} -> calm
  chronicle hazardous-terrain {
    event(medium-hazard[pitch, roll], t1)
    event(severe-hazard[pitch, roll], t2)
    t1<t2 ; t2-t1<W1
    when recognized { emit event(hazardous-terrain[pitch,roll],t) ; ask slow-down }
  }
  chronicle plain-terrain {
    occurs((N, +oo), no-hazard[pitch, roll], (t, t+W))
    when recognized { emit event(plain-terrain[pitch,roll],t); ask restore-nominal }
  }
}
"""


def test_the_shipped_rover_knowledge_base() -> None:
    kb = load_knowledge("rover")
    drive = kb.action("drive")
    assert [m.name for m in drive.modalities] == ["safe", "cruise", "agile"]
    assert speed_of(kb, "drive", "safe") < speed_of(kb, "drive", "cruise") < speed_of(kb, "drive", "agile")
    assert {c.name: c.direction for c in drive.chronicles} == {
        "hazardous-terrain": Direction.SLOW_DOWN,
        "plain-terrain": Direction.RESTORE_NOMINAL,
    }
    assert {r.event.name for r in drive.rules} == {"severe-hazard", "medium-hazard", "no-hazard", "safe"}
    assert kb.history_span == kb.constants["DELTA"]
    # the durative variant of the rover shares this knowledge
    assert load_knowledge("rover-acts").path == kb.path


def test_a_knowledge_base_in_the_thesis_syntax() -> None:
    kb = parse_knowledge(GOOD)
    drive = kb.action("drive")
    hazardous, plain = drive.chronicles
    assert [p.var for p in hazardous.patterns] == ["t1", "t2"]
    assert hazardous.emitted_text() == "hazardous-terrain[pitch, roll]"
    assert plain.occurs[0].minimum == 3 and plain.occurs[0].window == 4
    calm = drive.rules[3].condition
    assert getattr(calm, "qualities", None) == frozenset({Quality.NOMINAL, Quality.BORDER})
    assert kb.abstractions[0].delta == 2


def _error(text: str) -> InputError:
    with pytest.raises(InputError) as info:
        parse_knowledge(text, "kb.kb")
    return info.value


def _where(text: str, needle: str, occurrence: int = 1) -> tuple[int, int]:
    offset = -1
    for _ in range(occurrence):
        offset = text.index(needle, offset + 1)
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


@pytest.mark.parametrize(
    ("old", "new", "needle", "message"),
    [
        ("abs(d(roll)) > 3 ->", "abs(d(yaw)) > 3 ->", "yaw", "unknown status variable yaw"),
        ("t2-t1<W1", "t2-t1<W2", "W2", "undefined constant W2"),
        ("(N, +oo)", "(M, +oo)", "M,", "undefined constant M"),
        (
            "event(severe-hazard[pitch, roll], t2)",
            "event(severe[pitch, roll], t2)",
            "severe[",
            "unknown event",
        ),
        ("t1<t2 ; t2-t1<W1", "t1<t2 ; t2-t3<W1", "t3", "unknown time variable t3"),
        ("t1<t2 ; t2-t1<W1", "t1<t2 ; t2<t1", "hazardous-terrain {", "can never all hold"),
        ("t1<t2 ; t2-t1<W1", "t1<t2 ; t2-t1 W1", "W1\n", "unexpected"),
        ("; ask slow-down }", "}", "hazardous-terrain {", "does not say which way"),
        ("ask slow-down", "ask sideways", "sideways", "unknown direction"),
        ("modality agile speed 2", "modality agile speed 0.2", "drive", "safe < cruise < agile"),
        ("(N, +oo)", "(N, 5)", "5)", "only (N, +oo)"),
        ("attitude(roll, [t-2, t])", "attitude(roll, [t-2, now])", "now", "must end at t"),
    ],
)
def test_bad_knowledge_is_located(old: str, new: str, needle: str, message: str) -> None:
    assert old in GOOD
    text = GOOD.replace(old, new, 1)
    err = _error(text)
    assert message in err.message
    assert (err.line, err.column) == _where(text, needle), err


def test_malformed_chronicle_reports_the_token() -> None:
    text = GOOD.replace("event(medium-hazard[pitch, roll], t1)", "event(medium-hazard[pitch, roll] t1)")
    err = _error(text)
    assert (err.line, err.column) == _where(text, "t1)")
    assert "unexpected 't1'" in err.message
    assert str(err).startswith(f"kb.kb:{err.line}:{err.column}: ")


def test_missing_and_unknown_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no ActS knowledge base"):
        load_knowledge("zenotravel")
    empty = tmp_path / "x.kb"
    empty.write_text("  \n")
    with pytest.raises(InputError, match="empty file"):
        load_knowledge(empty)
    with pytest.raises(InputError, match="describes no action"):
        parse_knowledge("constant A = 1\n")
    with pytest.raises(InputError, match="not a finite number"):
        parse_knowledge("constant A = 1e999\n")
