"""The RAG of section III-D: eqs. (10)-(16), the kinematics and the closed-loop clock."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from pipeline.world.gait import (
    GaitParams,
    ReferenceGait,
    bezier,
    elapsed_time,
    foot_offsets,
    forward_kinematics,
    half_span,
    inverse_kinematics,
    leg_clocks,
    leg_phase,
)
from pipeline.world.robots import LEGS, STANDING_POSE, make_robot

PARAMS = GaitParams(swing_time=0.2, stance_time=0.2)


@pytest.fixture(params=["a1", "lite3"])
def robot(request):
    if request.param == "lite3":
        return make_robot("lite3", urdf=request.getfixturevalue("lite3_urdf"))
    return make_robot(request.param)


def random_poses(n: int, seed: int = 0) -> np.ndarray:
    """(n, 12) joint angles in a reachable region where the IK solution is unique."""
    rng = np.random.default_rng(seed)
    ab = rng.uniform(-0.3, 0.3, (n, 4))
    hip = rng.uniform(-1.4, -0.4, (n, 4))
    knee = rng.uniform(0.9, 2.4, (n, 4))
    return np.stack([ab, hip, knee], axis=-1).reshape(n, 12)


# -- eqs. (10)-(13): the clock ----------------------------------------------------------------

@pytest.mark.parametrize(("t", "t_td", "expected"), [
    (0.5, 0.6, 0.0),   # before the touch-down: clipped to 0
    (1.0, 0.2, 0.4),   # beyond a stride: clipped to T_stride
    (0.35, 0.2, 0.15),  # in between: t - t_td
])
def test_elapsed_time_clips_to_stride(t, t_td, expected):
    assert elapsed_time(t, t_td, PARAMS.stride_time) == pytest.approx(expected)


def test_leg_clocks_reference_fl():
    np.testing.assert_allclose(leg_clocks(0.05, "FL", PARAMS), [0.05, 0.25, 0.25, 0.05])


def test_leg_clocks_reference_fr():
    # Eq. (12b): offsets [0.5, 0, 0, 0.5] of a 0.4 s stride.
    np.testing.assert_allclose(leg_clocks(0.05, "FR", PARAMS), [0.25, 0.05, 0.05, 0.25])


def test_trot_pairs_share_a_clock():
    for ref in LEGS:
        tau = leg_clocks(0.13, ref, PARAMS)
        assert tau[0] == pytest.approx(tau[3]) and tau[1] == pytest.approx(tau[2])
        assert abs(tau[0] - tau[1]) == pytest.approx(PARAMS.stride_time / 2)


@pytest.mark.parametrize(("tau", "stance", "s"), [
    (0.1, True, 1.5),   # stance: S = 1 + tau / T_st
    (0.3, False, 0.5),  # swing: S = (tau - T_st) / T_sw
    (0.4, False, 1.0),  # tau = T_stride: end of swing
    (0.0, True, 1.0),
])
def test_leg_phase(tau, stance, s):
    s_out, stance_out = leg_phase(np.array([tau]), PARAMS)
    assert bool(stance_out[0]) is stance
    assert s_out[0] == pytest.approx(s)


# -- eqs. (14)-(15): the foot trajectory --------------------------------------------------------

def test_bezier_endpoints_are_first_and_last_control_points():
    points = np.array([0.3, -1.0, 2.0, 0.7, -0.4])
    np.testing.assert_allclose(bezier(points, np.array([0.0, 1.0])), [0.3, -0.4])


def test_cubic_bezier_midpoint():
    c = np.array([0.2, 1.5, -0.7, 0.9])
    assert bezier(c, 0.5) == pytest.approx((c[0] + 3 * c[1] + 3 * c[2] + c[3]) / 8)


def test_default_swing_peaks_at_swing_height():
    params = GaitParams(swing_height=0.07)
    s = np.linspace(0.0, 1.0, 101)
    z = params.swing_height * bezier(np.array(params.bezier_z), s)
    assert z[50] == pytest.approx(0.07, abs=1e-12)
    assert z.max() == pytest.approx(0.07, abs=1e-12)
    assert np.argmax(z) == 50


def offsets(s: float, stance: bool, span: float = 0.05, heading: float = 0.0,
            params: GaitParams = PARAMS) -> np.ndarray:
    return foot_offsets(np.array([s]), np.array([stance]), span, heading, params)[0]


def test_stance_runs_from_plus_to_minus_span():
    span = 0.05
    np.testing.assert_allclose(offsets(1.0, True, span), [span, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(offsets(2.0, True, span), [-span, 0.0, 0.0], atol=1e-12)
    mid = offsets(1.5, True, span)
    assert mid[0] == pytest.approx(0.0, abs=1e-12)
    assert mid[2] == pytest.approx(-PARAMS.stance_depth)


def test_swing_runs_from_minus_to_plus_span():
    span = 0.05
    np.testing.assert_allclose(offsets(0.0, False, span), [-span, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(offsets(1.0, False, span), [span, 0.0, 0.0], atol=1e-12)
    assert offsets(0.5, False, span)[2] == pytest.approx(PARAMS.swing_height)


@pytest.mark.parametrize(("s", "stance"), [(1.0, True), (1.25, True), (0.2, False), (1.0, False)])
def test_heading_rotates_the_track(s, stance):
    straight = offsets(s, stance, heading=0.0)
    assert straight[1] == 0.0
    diagonal = offsets(s, stance, heading=np.pi / 4)
    track = straight[0]
    assert diagonal[0] == pytest.approx(track * np.cos(np.pi / 4))
    assert diagonal[1] == pytest.approx(track * np.cos(np.pi / 4))
    assert diagonal[2] == pytest.approx(straight[2])


def test_half_span_from_speed_and_cap():
    params = GaitParams(stance_time=0.2, max_span=0.12)
    assert half_span(0.5, params) == pytest.approx(0.05)
    assert half_span(2.0, params) == pytest.approx(0.12)
    assert half_span(0.0, params) == 0.0


# -- eq. (16) and the forward kinematics ---------------------------------------------------------

def test_ik_inverts_fk(robot):
    for q in random_poses(20):
        p = forward_kinematics(q, robot)
        q_ik = inverse_kinematics(p, robot)
        np.testing.assert_allclose(forward_kinematics(q_ik, robot), p, atol=1e-6)
        np.testing.assert_allclose(q_ik, q, atol=1e-6)


def test_ik_of_standing_feet_is_standing_pose(robot):
    q = inverse_kinematics(forward_kinematics(robot.standing_pose, robot), robot)
    np.testing.assert_allclose(q, STANDING_POSE, atol=1e-9)
    np.testing.assert_allclose(q.reshape(4, 3), np.tile([0.0, -0.9, 1.8], (4, 1)), atol=1e-9)


def test_fk_matches_pybullet(robot):
    """hip offset + FK(q) is where PyBullet puts each foot: validates the sign convention."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(robot.urdf, [0, 0, 0], useFixedBase=True, physicsClientId=client)
        joints, links = {}, {}
        for j in range(pybullet.getNumJoints(body, physicsClientId=client)):
            info = pybullet.getJointInfo(body, j, physicsClientId=client)
            joints[info[1].decode()] = j
            links[info[12].decode()] = j
        for q in random_poses(5, seed=1):
            for name, angle in zip(robot.urdf_joint_names, robot.to_urdf(q), strict=True):
                pybullet.resetJointState(body, joints[name], angle, physicsClientId=client)
            feet = np.array([
                pybullet.getLinkState(body, links[f], computeForwardKinematics=1,
                                      physicsClientId=client)[4]
                for f in robot.foot_links])
            np.testing.assert_allclose(feet, robot.hip_offsets + forward_kinematics(q, robot), atol=3e-3)
    finally:
        pybullet.disconnect(client)


# -- the closed-loop clock -------------------------------------------------------------------------

NO_CONTACT = np.zeros(4)
ALL_CONTACT = np.ones(4)


def make_gait(ref_leg: str = "FL") -> ReferenceGait:
    params = GaitParams(swing_time=0.2, stance_time=0.2, lookahead=0.0)
    return ReferenceGait(make_robot("a1"), params, control_dt=0.02, ref_leg=ref_leg)


def test_fresh_gait_starts_with_reference_leg_at_touchdown():
    s, stance = make_gait().phase()
    np.testing.assert_array_equal(stance, [True, False, False, True])
    np.testing.assert_allclose(s, [1.0, 0.0, 0.0, 1.0])


def test_clock_waits_for_touchdown():
    gait = make_gait()
    for _ in range(30):
        gait.update(NO_CONTACT)
    s, stance = gait.phase()
    # Eq. (10) clips at T_stride: the reference leg waits at the end of its swing.
    assert not stance[0] and s[0] == pytest.approx(1.0)
    first = gait.command()
    for _ in range(10):
        gait.update(NO_CONTACT)
    s_later, _ = gait.phase()
    np.testing.assert_array_equal(s_later, s)
    np.testing.assert_array_equal(gait.command(), first)
    assert gait.t_touchdown == 0.0


def test_late_swing_contact_restarts_the_clock():
    gait = make_gait()
    for _ in range(17):  # t = 0.34: FL swing, S = 0.7
        gait.update(NO_CONTACT)
    s, stance = gait.phase()
    assert not stance[0] and s[0] >= gait.params.touchdown_window
    gait.update(ALL_CONTACT)
    assert gait.t_touchdown == gait.t
    s, stance = gait.phase()
    assert stance[0] and s[0] == pytest.approx(1.0)


@pytest.mark.parametrize("steps", [1, 5, 9, 11, 13])  # stance (t < 0.2) and early swing (S < 0.5)
def test_stance_or_early_swing_contact_is_ignored(steps):
    gait = make_gait()
    for _ in range(steps - 1):
        gait.update(NO_CONTACT)
    gait.update(ALL_CONTACT)
    assert gait.t_touchdown == 0.0
    assert gait.t == pytest.approx(0.02 * steps)


def test_only_the_reference_leg_restarts_the_clock():
    # The reference FR starts at touch-down like FL would: at t = 0.36 it is late in its swing.
    others, ref_only = np.array([1.0, 0.0, 1.0, 1.0]), np.array([0.0, 1.0, 0.0, 0.0])
    gait = make_gait("FR")
    for _ in range(17):
        gait.update(NO_CONTACT)
    gait.update(others)
    assert gait.t_touchdown == 0.0
    gait = make_gait("FR")
    for _ in range(17):
        gait.update(NO_CONTACT)
    gait.update(ref_only)
    assert gait.t_touchdown == gait.t == pytest.approx(0.36)


def test_unknown_reference_leg_lists_valid_legs():
    gait = make_gait()
    with pytest.raises(ValueError, match="FL, FR, HL, HR"):
        gait.set_reference_leg("RL")
    assert gait.ref_leg == "FL"


def test_switching_the_reference_leg_keeps_every_phase():
    robot = make_robot("a1")
    params = GaitParams(lookahead=0.0)
    gait = ReferenceGait(robot, params, ref_leg="FL")
    for _ in range(7):
        gait.update(np.zeros(4))
    before_s, before_stance = gait.phase()
    q_before = gait.command()
    gait.set_reference_leg("FR")
    after_s, after_stance = gait.phase()
    assert np.allclose(before_s, after_s) and np.array_equal(before_stance, after_stance)
    assert np.allclose(q_before, gait.command())
