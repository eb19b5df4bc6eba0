"""Property tests of Table I's six reward terms: on any physically plausible step each stays within
the bounds that rewards.py and docs/reproduction.md (item 7) state, whatever the inputs."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.world.rewards import reward_terms, total_reward, yaw_error

SETTINGS = settings(max_examples=300, deadline=None)

ANGLE = st.floats(-np.pi, np.pi)
SPEED = st.floats(0.0, 3.0)
"""Planar speeds (m/s) of the target, the base and the feet: the A1 commanded at up to 1 m/s,
a foot in swing or a falling robot up to 3."""


@st.composite
def planar(draw, speed=SPEED) -> np.ndarray:
    """A planar velocity of plausible magnitude in any direction (zero included)."""
    magnitude, heading = draw(speed), draw(ANGLE)
    return magnitude * np.array([np.cos(heading), np.sin(heading)])


@st.composite
def steps(draw) -> dict:
    """The inputs of ``reward_terms`` for one control step of a walking (or falling) robot."""
    return dict(
        target_vel=draw(planar(st.floats(0.0, 1.0))),
        base_vel_xy=draw(planar()),
        # Roll and pitch beyond max_tilt (0.8) end the episode, but the step that crosses it is
        # still scored; yaw anywhere (the error wraps), the target yaw anywhere too.
        rpy=np.array([draw(ANGLE), draw(ANGLE), draw(st.floats(-4 * np.pi, 4 * np.pi))]),
        target_yaw=draw(st.floats(-4 * np.pi, 4 * np.pi)),
        feet_vel_xy=np.stack([draw(planar()) for _ in range(4)]),
        energy=draw(st.floats(0.0, 100.0)),  # J in one 20 ms step: sum |tau qdot| dt >= 0
        body_contacts=draw(st.integers(0, 12)),  # links other than the feet on the ground
        feet_contact=np.array([draw(st.booleans()) for _ in range(4)], dtype=np.float64),
    )


@SETTINGS
@given(step=steps())
def test_every_reward_term_stays_within_its_stated_bounds(step):
    r1, r2, r3, r4, r5, r6 = reward_terms(**step)
    speed = float(np.linalg.norm(step["target_vel"]))
    # r1 = k1 exp(-5 ||v_hat - v||^2) with k1 = 1 - tanh(.^2) in (0, 1]: a tracking reward in [0, 1].
    assert 0.0 <= r1 <= 1.0
    # r2 = 1 - tanh((w2 |roll, pitch|)^2): in [0, 1], 1 only when level.
    assert 0.0 <= r2 <= 1.0
    # r3: each foot's velocity along the target direction, capped at the target speed, averaged
    # and scaled by k3 <= 1: at most the target speed, and no lower than the fastest foot going
    # backwards (it is not floored at 0). Zero target: no direction, so 0.
    assert r3 <= speed + 1e-12
    assert r3 >= -np.linalg.norm(step["feet_vel_xy"], axis=1).max() - 1e-12
    if speed == 0.0:
        assert r3 == 0.0
    # r4, r5 pass through: the step's energy (J) and the count of non-foot contacts.
    assert r4 == step["energy"] and r4 >= 0.0
    assert r5 == step["body_contacts"] and r5 >= 0.0
    # r6 = max(feet in the air - 2, 0): 0 for a trot, 1 or 2 beyond it.
    in_air = int(4 - step["feet_contact"].sum())
    assert r6 == max(in_air - 2, 0) and r6 in (0.0, 1.0, 2.0)


@SETTINGS
@given(step=steps())
def test_the_weighted_reward_is_at_most_the_sum_of_the_positive_terms_bounds(step):
    """The three positive weights on terms bounded above by 1, 1 and the target speed, the
    three negative ones on terms >= 0: no step is worth more than 1 + 0.5 + 0.2 |v_hat|."""
    terms = reward_terms(**step)
    speed = float(np.linalg.norm(step["target_vel"]))
    assert total_reward(terms) <= 1.0 + 0.5 + 0.2 * speed + 1e-12


@SETTINGS
@given(target=st.floats(-1e3, 1e3), yaw=st.floats(-1e3, 1e3))
def test_the_yaw_error_wraps_into_minus_pi_to_pi(target, yaw):
    error = yaw_error(target, yaw)
    assert -np.pi <= error <= np.pi
    # The same heading: the wrapped error differs from the raw one by whole turns.
    turns = (target - yaw - error) / (2 * np.pi)
    assert abs(turns - round(turns)) < 1e-9
