"""Table I reward terms, their weights and the MELV / MERP metrics."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.world.rewards import WEIGHTS, episode_metrics, reward_terms, total_reward

TARGET = np.array([0.5, 0.0])


def terms(**overrides) -> np.ndarray:
    """r1..r6 for a robot tracking TARGET perfectly, level, feet down, unless overridden."""
    kwargs = dict(target_vel=TARGET, base_vel_xy=TARGET.copy(), rpy=np.zeros(3), target_yaw=0.0,
                  feet_vel_xy=np.zeros((4, 2)), energy=0.0, body_contacts=0, feet_contact=np.ones(4))
    kwargs.update(overrides)
    return reward_terms(**kwargs)


def test_perfect_tracking():
    r = terms()
    assert r[0] == 1.0
    assert r[1] == 1.0
    assert r.shape == (6,)


def test_velocity_error_uses_squared_norm():
    error = np.array([0.1, -0.2])
    r1 = terms(base_vel_xy=TARGET - error)[0]
    assert r1 == pytest.approx(np.exp(-5.0 * np.sum(error**2)))


def test_yaw_error_scales_r1():
    error = np.array([0.1, 0.05])
    base = terms(base_vel_xy=TARGET + error)[0]
    yaw = 0.4
    r1 = terms(base_vel_xy=TARGET + error, rpy=np.array([0.0, 0.0, yaw]))[0]
    assert r1 == pytest.approx(base * (1.0 - np.tanh(yaw**2)))
    # The yaw error wraps: 2 pi - 0.4 counts like -0.4.
    wrapped = terms(base_vel_xy=TARGET + error, rpy=np.array([0.0, 0.0, 2 * np.pi - yaw]))[0]
    assert wrapped == pytest.approx(r1)


def test_tilt_lowers_r2():
    r2 = terms(rpy=np.array([0.3, 0.0, 0.0]))[1]
    assert r2 == pytest.approx(1.0 - np.tanh((2.0 * 0.3) ** 2))
    assert terms(rpy=np.array([0.3, 0.4, 0.0]))[1] == pytest.approx(1.0 - np.tanh((2.0 * 0.5) ** 2))


@pytest.mark.parametrize(("contact", "r6"), [
    ([1, 1, 1, 1], 0.0),
    ([1, 0, 0, 1], 0.0),  # a trot: two feet in the air
    ([1, 0, 0, 0], 1.0),
    ([0, 0, 0, 0], 2.0),
])
def test_feet_in_air_beyond_two(contact, r6):
    assert terms(feet_contact=np.array(contact, dtype=float))[5] == r6


def test_body_contacts_and_energy_pass_through():
    r = terms(body_contacts=3, energy=1.25)
    assert r[3] == 1.25
    assert r[4] == 3.0


def test_feet_velocity_capped_at_target_speed():
    feet = np.array([[2.0, 0.0], [0.25, 0.0], [0.0, 0.3], [-0.1, 0.0]])
    # Along the target (+x): 2.0 -> capped at 0.5; 0.25; 0.0 (sideways); -0.1.
    assert terms(feet_vel_xy=feet)[2] == pytest.approx((0.5 + 0.25 + 0.0 - 0.1) / 4)
    assert terms(feet_vel_xy=np.full((4, 2), [5.0, 0.0]))[2] == pytest.approx(0.5)


def test_total_reward_weights():
    np.testing.assert_array_equal(WEIGHTS, [1.0, 0.5, 0.2, -0.1, -0.1, -0.1])
    for i, w in enumerate(WEIGHTS):
        assert total_reward(np.eye(6)[i]) == pytest.approx(w)
    r = np.array([1.0, 1.0, 0.5, 2.0, 1.0, 1.0])
    assert total_reward(r) == pytest.approx(1.0 + 0.5 + 0.1 - 0.2 - 0.1 - 0.1)


def test_early_termination_counts_missing_steps_as_zero():
    episode = np.tile([1.0, 0.5, 0.0, 0.0, 0.0, 0.0], (100, 1))
    metrics = episode_metrics(episode, nominal_steps=500)
    assert metrics["MELV"] == pytest.approx(0.2)
    assert metrics["MERP"] == pytest.approx(0.1)
