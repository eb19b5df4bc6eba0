"""The cross-engine joint map: each of the 12 public joints, moved alone, moves the same foot the
same way in PyBullet and in MuJoCo, and each foot slot is the same physical foot in both.

Both engines read the joints and feet by URDF name (``urdf_joint_names``, ``foot_links``); a
MuJoCo model whose legs were relabelled (FL and FR exchanged, say) would still stand and walk,
and only a comparison foot by foot shows it. The robot is dropped from 1 m with no settling:
for the 0.1 s of a test it falls freely (5 cm), so no foot touches the floor or carries load, and
the feet, read in the base's own frame, move by the joints' kinematics alone in both engines.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.world import keys
from pipeline.world.robots import JOINT_NAMES, LEGS, NUM_JOINTS, RobotSpec, make_robot
from pipeline.world.sim import SimConfig, make_sim

ENGINES = ("pybullet", "mujoco")
OFFSET = 0.3
"""rad added to one joint's standing angle: inside every joint's limits on both robots, and
enough to move its foot 2-6 cm."""
STEPS = 5
"""Control steps (0.1 s) of the offset command: the PD (kp 150) gets there in a few hundredths."""


def airborne(robot: RobotSpec) -> RobotSpec:
    """``robot`` spawned at 1 m, so that it falls clear of the floor for the whole test."""
    return RobotSpec(**{**robot.__dict__, "base_height": 1.0})


def feet_in_base_frame(state: dict) -> np.ndarray:
    """(4, 3) foot positions relative to the base, in its frame (the engines' rpy is PyBullet's
    convention, R = Rz(yaw) Ry(pitch) Rx(roll): scipy's extrinsic xyz)."""
    rot = Rotation.from_euler("xyz", state[keys.BASE_RPY]).as_matrix()
    return (state[keys.FOOT_POS].reshape(4, 3) - state[keys.BASE_POS]) @ rot


def one_joint_moves(robot: RobotSpec, engine: str) -> dict:
    """Per engine: the standing feet (4, 3) and, for each joint moved alone by OFFSET, the change
    of every joint angle (12, 12) and of every foot (12, 4, 3) over STEPS control steps."""
    sim = make_sim(airborne(robot), SimConfig(engine=engine, settle_time=0.0))
    standing = np.array(robot.standing_pose)
    dq, dfeet, stand = np.zeros((NUM_JOINTS, NUM_JOINTS)), np.zeros((NUM_JOINTS, 4, 3)), None
    try:
        for j in range(NUM_JOINTS):
            start = sim.reset()
            command = standing.copy()
            command[j] += OFFSET
            for _ in range(STEPS):
                state = sim.step(command)
            assert state[keys.FOOT_CONTACT].sum() == 0, "a foot touched the floor: the fall is too short"
            stand = feet_in_base_frame(start)
            dq[j] = state[keys.JOINT_POS] - start[keys.JOINT_POS]
            dfeet[j] = feet_in_base_frame(state) - stand
    finally:
        sim.close()
    return {"stand": stand, "dq": dq, "dfeet": dfeet}


@pytest.fixture(scope="module", params=["a1", "lite3"])
def moves(request) -> dict[str, dict]:
    """Both engines' ``one_joint_moves`` of one robot, made once for the tests below."""
    if request.param == "lite3":
        robot = make_robot("lite3", urdf=request.getfixturevalue("lite3_urdf"))
    else:
        robot = make_robot(request.param)
    return {engine: one_joint_moves(robot, engine) for engine in ENGINES}


def test_each_foot_slot_is_the_same_physical_foot_in_both_engines(moves):
    """The standing feet agree within 1 cm, slot by slot (each foot is a quarter metre or more
    from the others): a model whose legs were relabelled, joints and feet alike, moves "the same
    foot" much the same way in the test below, but puts FL's foot where PyBullet has FR's."""
    stand = {engine: moves[engine]["stand"] for engine in ENGINES}
    gap = np.linalg.norm(stand["pybullet"] - stand["mujoco"], axis=1)
    assert gap.max() < 0.01, dict(zip(LEGS, gap.round(3)))
    # Left feet on the left (+y), front feet in front (+x): the slots are not just the same as
    # each other's but as LEGS says.
    assert np.array_equal(np.sign(stand["mujoco"][:, 1]), [1, -1, 1, -1])
    assert np.array_equal(np.sign(stand["mujoco"][:, 0]), [1, 1, -1, -1])


@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_each_joint_moved_alone_moves_the_same_foot_the_same_way_in_both_engines(moves, joint):
    j, leg = JOINT_NAMES.index(joint), JOINT_NAMES.index(joint) // 3
    others = [k for k in range(4) if k != leg]
    for engine in ENGINES:
        dq, dfeet = moves[engine]["dq"][j], moves[engine]["dfeet"][j]
        # The joint read back is the one commanded, and it alone moved: its neighbours on the
        # leg and the other legs only give way by the PD's lag to the swinging leg's reaction.
        assert dq[j] == pytest.approx(OFFSET, abs=0.05), (engine, dq.round(3))
        assert np.abs(np.delete(dq, j)).max() < 0.03, (engine, dq.round(3))
        moved = np.linalg.norm(dfeet[leg])
        assert moved > 0.02, (engine, dfeet.round(3))
        assert np.linalg.norm(dfeet[others], axis=1).max() < 0.1 * moved, (engine, dfeet.round(3))
    # The same way: along the axis the foot moves most in PyBullet, the same sign in MuJoCo; and
    # along every axis it moves 5 mm or more. A left and a right leg move alike along their main
    # axes, but an abduction lifts one side's foot and lowers the other's: a model with FL and FR
    # exchanged, joints and feet alike, fails FL_ab and FR_ab here (and the slot test above).
    pb, mj = moves["pybullet"]["dfeet"][j, leg], moves["mujoco"]["dfeet"][j, leg]
    axis = int(np.argmax(np.abs(pb)))
    assert np.sign(mj[axis]) == np.sign(pb[axis]), (joint, "xyz"[axis], pb.round(3), mj.round(3))
    clear = np.abs(pb) >= 0.005
    assert np.array_equal(np.sign(mj[clear]), np.sign(pb[clear])), (joint, pb.round(3), mj.round(3))
