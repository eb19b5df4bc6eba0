"""Property tests of eq. (16): the IK puts each foot where it was asked, anywhere in the leg's
reachable workspace (every foot position some pose within the joint limits reaches), on both
robots; and it never returns NaN, even for a target out of reach (docs/reproduction.md, item 6)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.world.gait import forward_kinematics, inverse_kinematics
from pipeline.world.robots import make_robot

SETTINGS = settings(max_examples=200, deadline=None)
TOLERANCE = 1e-5
"""m (0.01 mm): the IK is closed form; its one clamp (the foot's distance from the abduction
axis, at least 1e-6 m from the thigh plane's offset) moves a foot by about 1e-6 m."""


@pytest.fixture(scope="module", params=["a1", "lite3"])
def robot(request):
    """Both robots (module scope: hypothesis reruns the test body, not its fixtures). Lite3's
    URDF is not shipped: ``lite3_urdf`` skips its case where it is absent. The two differ in
    what the IK must get right: Lite3's thigh and shank lengths differ, A1's do not."""
    if request.param == "lite3":
        return make_robot("lite3", urdf=request.getfixturevalue("lite3_urdf"))
    return make_robot(request.param)


def poses_within_limits(robot) -> st.SearchStrategy[np.ndarray]:
    """(12,) joint angles anywhere inside ``robot``'s limits (paper convention), each leg its own."""
    return st.tuples(*(st.floats(lo, hi) for lo, hi in zip(robot.joint_lower, robot.joint_upper))).map(
        np.array)


@SETTINGS
@given(data=st.data())
def test_ik_then_fk_returns_every_reachable_foot_target(robot, data):
    """Targets are FK images of poses within the limits, so each is reachable; the IK may pick
    another pose for it (the knee bent the other way, or the leg's plane flipped), but the
    foot must land on the target."""
    q = data.draw(poses_within_limits(robot))
    target = forward_kinematics(q, robot)
    reached = forward_kinematics(inverse_kinematics(target, robot), robot)
    np.testing.assert_allclose(reached, target, rtol=0.0, atol=TOLERANCE)


@SETTINGS
@given(data=st.data())
def test_ik_then_fk_returns_every_foot_target_of_the_trot(robot, data):
    """The region the RAG commands (hip in [-1.4, -0.4], knee in [0.9, 2.4], small abduction):
    there the IK's solution is unique, so it also returns the pose itself."""
    q = np.array([data.draw(st.floats(lo, hi)) for _ in range(4)
                  for lo, hi in ((-0.3, 0.3), (-1.4, -0.4), (0.9, 2.4))])
    target = forward_kinematics(q, robot)
    q_ik = inverse_kinematics(target, robot)
    np.testing.assert_allclose(forward_kinematics(q_ik, robot), target, rtol=0.0, atol=TOLERANCE)
    np.testing.assert_allclose(q_ik, q, rtol=0.0, atol=1e-6)


@SETTINGS
@given(target=st.lists(st.floats(-1.0, 1.0), min_size=12, max_size=12).map(np.array))
def test_ik_of_any_target_within_a_metre_is_finite(robot, target):
    """Most of these targets are out of reach (beyond the stretched leg, or inside the
    abduction offset's cylinder): the IK clamps them to the workspace, never returns NaN."""
    assert np.all(np.isfinite(inverse_kinematics(target.reshape(4, 3), robot)))
