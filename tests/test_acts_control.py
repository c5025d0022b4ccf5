"""ActS's Status Estimator, Status Interpreter, Active Controller (Alg. 12) and the tick of the façade."""

from __future__ import annotations

import pytest

from flexrr.acts.acts import ActS, Heuristic, invariant_from_action, speed_of
from flexrr.acts.control import ActiveController
from flexrr.acts.interpret import StatusInterpreter
from flexrr.acts.knowledge import Direction, Quality, load_knowledge
from flexrr.acts.status import SampleError, StatusEstimator
from flexrr.lang.load import domain_from_text
from flexrr.supervise.environment import Sample

KB = load_knowledge("rover")
DRIVE = KB.action("drive")
MMA = ("safe", "cruise", "agile")
SLOW, RESTORE, FAST = Direction.SLOW_DOWN, Direction.RESTORE_NOMINAL, Direction.SPEED_UP

DOMAIN = """
(define (domain acts-toy)
  (:requirements :typing :fluents)
  (:types robot site)
  (:predicates (in ?r - robot ?l - site))
  (:functions (pitch ?r - robot) (roll ?r - robot) (pitch-derivative ?r - robot) (roll-derivative ?r - robot))
  (:action drive
    :parameters (?r - robot ?a - site ?b - site)
    :precondition (in ?r ?a)
    :condition (over all (and (<= (roll ?r) 30) (>= (roll ?r) -30)
                              (<= (roll-derivative ?r) 5) (>= (roll-derivative ?r) -5)
                              (<= (- (pitch-derivative ?r)) 5)))
    :effect (and (in ?r ?b) (not (in ?r ?a)))))
"""


def controller(
    heuristic: Heuristic = Heuristic.THESIS, order: tuple[str, ...] = MMA, **kw: object
) -> ActiveController:
    return ActiveController(DRIVE, order, heuristic, **kw)  # type: ignore[arg-type]


def test_candidates_follow_speed_order() -> None:
    c = controller()
    assert c.candidates("agile", "agile", SLOW) == ["safe", "cruise"]
    assert c.candidates("safe", "cruise", FAST) == ["cruise", "agile"]
    assert c.candidates("safe", "agile", RESTORE) == ["cruise", "agile"]
    assert c.candidates("cruise", "cruise", RESTORE) == []


def test_one_change_at_most_and_nothing_without_a_chronicle() -> None:
    c = controller()
    assert c.choose("cruise", "cruise", []) is None
    assert c.choose("safe", "cruise", [SLOW]) is None  # already the slowest
    assert c.choose("cruise", "cruise", [RESTORE]) is None  # already nominal
    assert c.choose("agile", "agile", [SLOW, SLOW]) == "safe"  # one modality, not a sequence


def test_slowing_down_wins_over_restoring() -> None:
    assert controller().choose("cruise", "agile", [RESTORE, SLOW]) == "safe"


def test_safe_modalities_rank_first() -> None:
    c = controller()
    # by MMA order alone agile -> safe; only cruise is safe for the rest of the plan
    assert c.choose("agile", "agile", [SLOW]) == "safe"
    assert c.choose("agile", "agile", [SLOW], lambda: ("cruise", "agile")) == "cruise"
    # no candidate is safe: still slow down (safety of the rover first), by MMA order
    assert c.choose("agile", "agile", [SLOW], lambda: ("agile",)) == "safe"
    calls: list[int] = []
    c.choose("cruise", "cruise", [], lambda: calls.append(1) or ())
    assert calls == []  # the kernel check runs only when a chronicle asks for something


def test_ties_follow_the_mma_order() -> None:
    assert controller(order=("agile", "cruise", "safe")).choose("agile", "agile", [SLOW]) == "cruise"
    assert controller(order=MMA).choose("agile", "agile", [SLOW]) == "safe"


def test_closest_heuristic() -> None:
    c = controller(Heuristic.CLOSEST)
    assert c.choose("agile", "agile", [SLOW]) == "cruise"
    assert c.choose("safe", "agile", [RESTORE]) == "cruise"
    # safety still ranks first
    assert c.choose("agile", "agile", [SLOW], lambda: ("safe",)) == "safe"


def test_most_room_heuristic() -> None:
    room = {"safe": 1.0, "cruise": 3.0, "agile": 2.0}
    c = controller(Heuristic.MOST_ROOM, room=room.__getitem__)
    assert c.choose("agile", "agile", [SLOW]) == "cruise"
    assert c.choose("safe", "agile", [RESTORE]) == "cruise"
    assert c.choose("safe", "agile", [RESTORE], lambda: ("agile",)) == "agile"
    with pytest.raises(ValueError, match="room"):
        controller(Heuristic.MOST_ROOM)


def test_estimator_derivatives_history_and_abstractions() -> None:
    est = StatusEstimator(KB)
    s0 = est.observe(Sample(0.0, {"pitch": 1.0, "roll": 2.0}))
    assert s0.derivatives == (0.0, 0.0)
    s1 = est.observe(Sample(2.0, {"pitch": 3.0, "roll": -2.0}))
    assert s1.derivative("pitch") == pytest.approx(1.0) and s1.fluent("roll-derivative") == pytest.approx(
        -2.0
    )
    measured = est.observe(Sample(3.0, {"pitch": 3.0, "roll": 15.0, "roll-derivative": 0.25}))
    assert measured.derivative("roll") == 0.25
    roll_slot = next(k for k, a in enumerate(KB.abstractions) if KB.variables[a.variable].name == "roll")
    assert measured.qualities[roll_slot] is Quality.BORDER  # |15| is outside [-12, 12]
    later = est.observe(Sample(7.0, {"pitch": 0.0, "roll": 0.0}))
    assert later.qualities[roll_slot] is Quality.NOMINAL  # the border sample left the 3 s window
    assert len(est.history) == 1
    with pytest.raises(SampleError, match="roll"):
        est.observe(Sample(8.0, {"pitch": 0.0}))
    with pytest.raises(SampleError, match="finite"):
        est.observe(Sample(8.0, {"pitch": float("nan"), "roll": 0.0}))
    with pytest.raises(SampleError, match="after"):
        est.observe(Sample(7.0, {"pitch": 0.0, "roll": 0.0}))


def test_interpreter_rules() -> None:
    est, interp = StatusEstimator(KB), StatusInterpreter(DRIVE.rules)
    est.observe(Sample(0.0, {"pitch": 0.0, "roll": 0.0}))

    def names(roll: float, t: float) -> set[str]:
        return {e.event.name for e in interp.interpret(est.observe(Sample(t, {"pitch": 0.0, "roll": roll})))}

    assert names(4.0, 1.0) == {"severe-hazard", "safe"}  # d roll = 4 > 3.5
    assert names(6.5, 2.0) == {"medium-hazard", "safe"}  # d roll = 2.5
    assert names(7.0, 3.0) == {"no-hazard", "safe"}
    assert names(20.0, 4.0) == {"severe-hazard"}  # roll left the nominal range


def test_invariant_from_the_over_all_condition() -> None:
    action = domain_from_text(DOMAIN).action("drive")
    assert action is not None
    est = StatusEstimator(KB)
    for kb in (KB, None):
        check = invariant_from_action(action, kb=kb)
        est.reset()
        assert check(est.observe(Sample(0.0, {"pitch": 0.0, "roll": 29.0}))) is None
        assert (
            check(est.observe(Sample(1.0, {"pitch": -6.0, "roll": 29.0})))
            == "(<= (- (pitch-derivative ?r)) 5)"
        )
        assert check(est.observe(Sample(2.0, {"pitch": -6.0, "roll": 31.0}))) == "(<= (roll ?r) 30)"
    bad = domain_from_text(
        DOMAIN.replace("(<= (roll ?r) 30)", "(<= (yaw ?r) 30)").replace(
            "(:functions", "(:functions (yaw ?r - robot)"
        )
    )
    bad_action = bad.action("drive")
    assert bad_action is not None
    with pytest.raises(ValueError, match="yaw"):
        invariant_from_action(bad_action, kb=KB)


def acts(**kw: object) -> ActS:
    action = domain_from_text(DOMAIN).action("drive")
    assert action is not None
    a = ActS(KB, "drive", MMA, invariant_from_action(action, kb=KB), **kw)  # type: ignore[arg-type]
    a.start("cruise", 0.0)
    return a


def test_violation_aborts_in_the_tick_it_is_observed() -> None:
    a = acts()
    first = a.tick(Sample(0.0, {"pitch": 0.0, "roll": 0.0}))
    assert first.violation is None
    tick = a.tick(Sample(1.0, {"pitch": 0.0, "roll": 5.5}))  # d roll = 5.5 > 5
    assert tick.violation == "(<= (roll-derivative ?r) 5)"
    assert tick.switch_to is None and tick.events == () and tick.recognised == ()
    assert tick.status.derivative("roll") == pytest.approx(5.5)


def test_a_tick_slows_down_on_hazardous_terrain_and_restores_on_plain() -> None:
    safe_calls: list[float] = []
    a = acts(safe=lambda: safe_calls.append(1.0) or MMA)
    rolls = [0.0, 2.5, 5.0, 9.0]  # d roll: 2.5 medium, 2.5 medium, 4 severe
    ticks = [a.tick(Sample(float(t), {"pitch": 0.0, "roll": r})) for t, r in enumerate(rolls)]
    assert [r.chronicle for r in ticks[-1].recognised] == ["hazardous-terrain"]
    assert ticks[-1].switch_to == "safe" and a.modality == "safe"
    assert ticks[-1].recognised[0].emitted == "hazardous-terrain[pitch, roll]"
    assert all(t.switch_to is None for t in ticks[:-1]) and len(safe_calls) == 1
    t = 4.0
    calm = []
    while not calm:
        tick = a.tick(Sample(t, {"pitch": 0.0, "roll": 9.0}))
        calm = [r for r in tick.recognised if r.direction is Direction.RESTORE_NOMINAL]
        t += 1.0
    assert tick.switch_to == "cruise" and a.modality == "cruise"
    # N calm samples within W: t = 4..14 and the first one (t = 0, d roll = 0), still inside the window
    assert tick.time == 4.0 + KB.constants["N"] - 2 and tick.time <= KB.constants["W"]
    assert speed_of(KB, "drive", a.modality) == 1.0


def test_start_is_needed_and_checks_the_modality() -> None:
    action = domain_from_text(DOMAIN).action("drive")
    assert action is not None
    a = ActS(KB, "drive", MMA, invariant_from_action(action))
    with pytest.raises(RuntimeError):
        a.tick(Sample(0.0, {"pitch": 0.0, "roll": 0.0}))
    with pytest.raises(ValueError):
        a.start("warp", 0.0)
