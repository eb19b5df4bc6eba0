"""The online selection module's rules: the rolling window, when it reads, and the hysteresis."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.world import keys
from pipeline.world.online_selection import OnlineSelection, OnlineSelectionConfig
from pipeline.world.robots import LEGS


def _probs(leg: str, p: float) -> np.ndarray:
    out = np.full(4, (1.0 - p) / 3)
    out[LEGS.index(leg)] = p
    return out


def test_the_window_keeps_the_last_transitions_and_reads_every_k_steps():
    module = OnlineSelection(OnlineSelectionConfig(window=4, every=3))
    due = [module.push(np.full(2, float(t))) for t in range(12)]
    # full after 4 pushes; then a reading every 3 steps
    assert [t for t, d in enumerate(due) if d] == [3, 6, 9]
    assert module.context()[:, 0].tolist() == [8.0, 9.0, 10.0, 11.0]  # oldest dropped


# The hysteresis tests below run without the still-joint gate (still_std=0): they read no transitions.


def test_a_single_confident_reading_never_switches():
    module = OnlineSelection(OnlineSelectionConfig(still_std=0.0, hold=3, confidence=0.9))
    for step in range(20):  # FL read at 0.99 once in every three readings, the rest unsure
        leg = module.read(step, _probs("FL", 0.99) if step % 3 == 0 else _probs("HR", 0.5))
        assert leg == "FL"
    assert module.decided is None and module.decisions == []


def test_alternating_confident_legs_never_decide():
    module = OnlineSelection(OnlineSelectionConfig(still_std=0.0, hold=2, confidence=0.9))
    for step in range(20):
        module.read(step, _probs("FL" if step % 2 else "HL", 0.95))
    assert module.decided is None


def test_hold_readings_in_a_row_decide_and_switch_only_off_an_injured_reference_leg():
    module = OnlineSelection(OnlineSelectionConfig(still_std=0.0, hold=3, confidence=0.9))
    legs = [module.read(step, _probs("FL", 0.95)) for step in range(3)]
    assert legs == ["FL", "FL", "FR"]  # the third confident FL reading decides: FR leads now
    assert module.decisions == [{"step": 2, "leg": "FL", "reference_leg": "FR", "switched": True}]
    # Then HR is read, held: decided, but FR stays a safe reference leg ... the first preferred
    # leg not injured is FL again, so the RAG goes back to FL.
    for step in range(3, 6):
        module.read(step, _probs("HR", 0.99))
    assert module.decided == "HR" and module.reference_leg == "FL"
    assert [d["switched"] for d in module.decisions] == [True, True]
    # unsure readings keep the decision
    for step in range(6, 12):
        assert module.read(step, _probs("FL", 0.6)) == "FL"
    assert module.decided == "HR" and len(module.decisions) == 2


def test_a_decision_for_a_leg_other_than_the_reference_keeps_the_leg():
    module = OnlineSelection(OnlineSelectionConfig(still_std=0.0, hold=1, confidence=0.5))
    assert module.read(0, _probs("HL", 0.8)) == "FL"
    assert module.decided == "HL" and module.decisions[0]["switched"] is False
    assert module.summary()["switches"] == 0


def _moving(step: int, still: int | None = None) -> np.ndarray:
    """A context transition whose joints swing by 0.15 rad (one held at 0.5 if ``still``)."""
    t = np.zeros(2 * keys.STATE_DIM + 13)
    q = 0.15 * np.sin(0.7 * step + np.arange(12))
    if still is not None:
        q[still] = 0.5
    t[keys.state_slice(keys.JOINT_POS)] = q
    return t


def test_the_still_joint_gate_keeps_a_healthy_robot_from_deciding_whatever_the_recognizer_says():
    module = OnlineSelection(OnlineSelectionConfig(window=8, every=1, still_window=4, hold=2))
    for step in range(40):  # every joint moves; the recognizer reads FL at 0.99 every step
        if module.push(_moving(step)):
            module.read(step, _probs("FL", 0.99))
    assert module.readings and module.decided is None and not any(r["gate"] for r in module.readings)
    for step in range(40, 60):  # FR_knee (index 5) locks: the gate opens once 4 still transitions are in
        if module.push(_moving(step, still=5)):
            module.read(step, _probs("FR", 0.99))
    assert module.still_joint() == 5
    assert module.decided == "FR" and module.decisions[0]["step"] == 40 + 3 + 1  # open at 43, held at 44


@pytest.mark.parametrize("field, value", [("window", 0), ("every", 0), ("hold", 0), ("confidence", 0.0),
                                          ("confidence", 1.5), ("still_std", -0.1), ("still_window", 0)])
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"online selection {field} .* out of range"):
        OnlineSelectionConfig(**{field: value})
