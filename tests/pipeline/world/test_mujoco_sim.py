"""The MuJoCo world against the PyBullet one: the same robot, the same stuck-joint tolerance,
the same interface; a missing package is one line."""

from __future__ import annotations

import mujoco  # the sim2sim extra: make test installs it, so a missing one fails
import numpy as np
import pytest

from pipeline.world import keys
from pipeline.world.errors import BadInput
from pipeline.world.faults import parse_faults
from pipeline.world.mujoco_sim import MujocoSim, compile_robot
from pipeline.world.robots import JOINT_NAMES, make_robot
from pipeline.world.sim import QuadrupedSim, SimConfig, make_sim

ROBOT = make_robot("a1")
SHORT = SimConfig(settle_time=0.1)


def test_the_model_has_the_urdfs_joints_limits_and_masses():
    model, _ = compile_robot(ROBOT, 1000.0, 1.0)
    sim = QuadrupedSim(ROBOT, SHORT)
    for name, j in zip(ROBOT.urdf_joint_names, sim.joints):
        info = sim.p.getJointInfo(sim.body, j)
        mj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert mj >= 0 and model.jnt_limited[mj]
        assert np.allclose(model.jnt_range[mj], [info[8], info[9]], atol=1e-9), name
    masses = [sim.p.getDynamicsInfo(sim.body, -1)[0]]
    masses += [sim.p.getDynamicsInfo(sim.body, j)[0] for j in range(sim.p.getNumJoints(sim.body))]
    assert model.body_mass.sum() == pytest.approx(sum(masses), rel=1e-6)  # 12.458 kg
    assert model.opt.timestep == pytest.approx(1e-3)
    sim.close()


def _stood(robot, engine: str) -> dict:
    """The state after half a second (25 control steps) holding the standing pose."""
    sim = make_sim(robot, SimConfig(engine=engine))
    state = sim.reset()
    for _ in range(25):
        state = sim.step(np.array(robot.standing_pose))
    sim.close()
    return state


def test_standing_height_and_posture_agree_within_a_centimetre():
    heights = {}
    for engine in ("pybullet", "mujoco"):
        state = _stood(ROBOT, engine)
        heights[engine] = state[keys.BASE_POS][2]
        assert np.abs(state[keys.BASE_RPY][:2]).max() < 0.02 and state[keys.FOOT_CONTACT].all(), engine
        assert np.abs(state[keys.JOINT_POS] - ROBOT.standing_pose).max() < 0.1, engine
    assert abs(heights["pybullet"] - heights["mujoco"]) < 0.01


@pytest.mark.parametrize("onset", [None, 0.3])
def test_a_stuck_joint_holds_under_the_pybullet_tolerance(onset):
    """The PyBullet tests' tolerance (0.02 rad from the second step after the lock) while the
    other joints move; with an onset it locks where it is."""
    sim = make_sim(ROBOT, SimConfig(engine="mujoco", settle_time=0.05))
    knee = JOINT_NAMES.index("FL_knee")
    sim.reset(parse_faults(["FL_knee=stuck:2.2"]), onset=onset)
    angles = []
    for k in range(50):
        command = np.array(ROBOT.standing_pose) + 0.3 * np.sin(k / 3.0)
        angles.append(sim.step(command)[keys.JOINT_POS][knee])
    start = 0 if onset is None else sim.onset_step + 2
    held = sim.fault.values[0]
    assert np.max(np.abs(np.array(angles[start:]) - held)) < 0.02
    if onset is not None:
        assert sim.onset_step == 15 and np.ptp(angles[:15]) > 0.2 and abs(held - 2.2) > 0.1


def test_free_and_weak_faults_act_as_in_pybullet():
    sim = make_sim(ROBOT, SimConfig(engine="mujoco", settle_time=0.05))
    sim.reset(parse_faults(["FR_knee=free", "HL_hip=weak:0.2"]))
    for _ in range(3):
        sim.step(np.array(ROBOT.standing_pose) + 0.5)
    tau = sim.applied_torque
    assert tau[JOINT_NAMES.index("FR_knee")] == 0.0  # no torque on a free joint
    hip = JOINT_NAMES.index("HL_hip")
    assert abs(tau[hip]) <= 0.2 * ROBOT.torque_limit[hip] + 1e-9


def test_the_same_state_keys_and_shapes_as_pybullet():
    a = QuadrupedSim(ROBOT, SHORT).reset()
    b = MujocoSim(ROBOT, SHORT).reset()
    assert set(a) == set(b)
    for key in a:
        assert np.shape(a[key]) == np.shape(b[key]), key


def test_a_missing_mujoco_is_one_line_naming_the_extra(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    with pytest.raises(BadInput, match=r"pip install -e '\.\[sim2sim\]'"):
        make_sim(ROBOT, SimConfig(engine="mujoco"))


def test_rough_terrain_is_refused_in_mujoco():
    with pytest.raises(BadInput, match="valid: --terrain flat with --engine mujoco"):
        make_sim(ROBOT, SimConfig(engine="mujoco", terrain="rough"))


def test_pybullet_stays_the_default_engine():
    assert SimConfig().engine == "pybullet" and isinstance(make_sim(ROBOT, SHORT), QuadrupedSim)
    with pytest.raises(ValueError, match="valid choices: pybullet, mujoco"):
        make_sim(ROBOT, SimConfig(engine="ode"))


def test_lite3_stands_in_both_engines_within_a_centimetre(lite3_urdf):
    robot = make_robot("lite3", lite3_urdf)
    heights = {}
    for engine in ("pybullet", "mujoco"):
        state = _stood(robot, engine)
        assert state[keys.FOOT_CONTACT].all() and not state["fell"], engine
        heights[engine] = state[keys.BASE_POS][2]
    assert abs(heights["pybullet"] - heights["mujoco"]) < 0.01
