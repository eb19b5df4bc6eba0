"""The fault-kind registry: a free joint gets no torque, a weak one never more than its cut limit."""

import numpy as np
import pytest

from pipeline.world import keys
from pipeline.world.faults import FAULT_KINDS, Fault, FaultError, parse_faults, parse_stuck
from pipeline.world.pybullet_sim import QuadrupedSim
from pipeline.world.robots import JOINT_NAMES, make_robot
from pipeline.world.sim import SimConfig

ONE_SUBSTEP = SimConfig(action_repeat=1)  # every control step is one PD substep: each is checked


def _drive(sim: QuadrupedSim, robot, steps: int = 300):
    """Command every joint to alternate limits (maximal opposing torques); yield after each substep."""
    for k in range(steps):
        target = robot.joint_upper if (k // 25) % 2 == 0 else robot.joint_lower
        sim.step(target)
        yield k


def test_registry_holds_the_kinds_in_encoding_order():
    assert list(FAULT_KINDS) == ["stuck", "free", "weak", "offset"]
    fault = parse_faults(["FL_knee=1.8", "HR_hip=weak:0.3", "FR_ab=free"])
    by_joint = sorted(fault.specs(), key=lambda s: JOINT_NAMES.index(s.split("=")[0]))
    assert Fault.from_arrays(*fault.to_arrays()).specs() == by_joint  # the reset-tensordict encoding
    assert fault.as_dict() == {"FL_knee": 1.8}  # the stuck joints only


def test_free_joint_gets_no_torque_at_all():
    robot = make_robot("a1")
    sim = QuadrupedSim(robot, ONE_SUBSTEP)
    sim.reset(parse_faults(["FL_knee=free"]))
    knee = JOINT_NAMES.index("FL_knee")
    hip = JOINT_NAMES.index("FL_hip")
    angles, hip_torque = [], []
    for _ in _drive(sim, robot):
        # PyBullet's getJointState(...)[3] cannot tell: with a zero-force motor it keeps
        # reporting the last torque it applied. So: no torque sent, and the joint moves freely.
        assert sim.applied_torque[knee] == 0.0
        angles.append(robot.joint_sign[knee] * sim.p.getJointState(sim.body, sim.joints[knee])[0])
        hip_torque.append(abs(sim.applied_torque[hip]))
    assert max(hip_torque) > 1.0  # the other joints of the leg are driven hard
    assert np.ptp(angles) > 0.05  # the free knee swings instead of holding
    sim.close()


@pytest.mark.parametrize("fraction", [0.3, 0.6])
def test_weak_motor_never_exceeds_its_cut_limit(fraction):
    robot = make_robot("a1")
    sim = QuadrupedSim(robot, ONE_SUBSTEP)
    sim.reset(parse_faults([f"HR_hip=weak:{fraction}"]))
    weak, healthy = JOINT_NAMES.index("HR_hip"), JOINT_NAMES.index("HL_hip")
    cut = fraction * robot.torque_limit[weak]
    peak_weak = peak_healthy = 0.0
    for _ in _drive(sim, robot):
        assert abs(sim.applied_torque[weak]) <= cut + 1e-9
        peak_weak = max(peak_weak, abs(sim.applied_torque[weak]))
        peak_healthy = max(peak_healthy, abs(sim.applied_torque[healthy]))
    assert peak_weak == pytest.approx(cut)  # it saturates at the cut limit, so the check bites
    assert peak_healthy > cut  # the same joint on the other side is not limited
    sim.close()


@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_an_encoder_offset_reports_the_true_angle_plus_it_and_the_pd_holds_the_joint_off_by_it(engine):
    from pipeline.world.sim import make_sim

    robot = make_robot("a1")
    knee = JOINT_NAMES.index("HR_knee")
    read = {}
    for offset in (0.0, 0.15):
        sim = make_sim(robot, SimConfig(engine=engine))
        fault = parse_faults([f"HR_knee=offset:{offset}"]) if offset else Fault()
        state = sim.reset(fault)
        for _ in range(25):  # hold the standing pose for half a second
            state = sim.step(np.asarray(robot.standing_pose))
        true = robot.joint_sign[knee] * sim._joint_state()[0][knee]
        read[offset] = (state[keys.JOINT_POS][knee], true)
        sim.close()
    (seen0, true0), (seen1, true1) = read[0.0], read[0.15]
    assert seen1 - true1 == pytest.approx(0.15, abs=1e-9) and seen0 == pytest.approx(true0, abs=1e-12)
    # Held at the command minus the offset (the knee's sag under the body's weight differs a little
    # at the other angle), while it reports about the healthy angle.
    assert true1 == pytest.approx(true0 - 0.15, abs=0.05) and seen1 == pytest.approx(seen0, abs=0.05)


def test_a_joint_locked_before_swings_free_in_the_next_episode():
    robot = make_robot("a1")
    sim = QuadrupedSim(robot, ONE_SUBSTEP)
    sim.reset(parse_stuck(["FL_knee=2.1"]))
    sim.reset(parse_faults(["FL_knee=free"]))  # the position motor of the lock must be gone
    knee = JOINT_NAMES.index("FL_knee")
    angles = []
    for _ in _drive(sim, robot, steps=100):
        assert sim.applied_torque[knee] == 0.0
        angles.append(robot.joint_sign[knee] * sim.p.getJointState(sim.body, sim.joints[knee])[0])
    assert np.abs(np.array(angles) - 2.1).max() > 0.1  # a lock would hold it within 0.01 rad
    sim.close()


@pytest.mark.parametrize("spec, problem", [
    ("FL_knee=zap:1", "unknown fault kind 'zap'"),
    ("FL_knee=free:1", "takes no value"),
    ("HR_hip=weak", "torque fraction for HR_hip is missing"),
    ("HR_hip=weak:0", "out of range; valid: more than 0, at most 1"),
    ("HR_hip=weak:1.5", "out of range"),
    ("HR_hip=weak:nan", "not a finite number"),
])
def test_bad_fault_texts_name_the_problem(spec, problem):
    with pytest.raises(FaultError, match=problem):
        parse_faults([spec])


def test_a_joint_named_twice_is_an_error_not_an_override():
    with pytest.raises(FaultError, match="named twice"):
        parse_faults(["FL_knee=1.8", "FL_knee=2.0"])
    with pytest.raises(FaultError, match="named twice"):
        parse_faults(["FL_knee=1.8", "FL_knee=free"])


def test_stuck_flag_refuses_other_kinds_and_points_to_fault():
    with pytest.raises(FaultError, match="--fault FL_knee=free"):
        parse_stuck(["FL_knee=free"])


def test_a_new_kind_is_one_class_plus_one_registry_entry(monkeypatch):
    """What README's "How to add a fault kind" promises: parsing, the reset encoding and the
    sim take a kind registered at the end of ``FAULT_KINDS`` with nothing else changed."""
    from pipeline.world.faults import FaultKind
    from pipeline.world.faults.base import finite_number

    class Offset(FaultKind):  # an encoder offset: the joint starts (and is held) displaced
        name = "offset"
        value_help = "angle offset (rad)"

        def parse_value(self, joint, text):
            return finite_number(text, "offset", joint, f"{joint}=offset:0.1")

        def apply(self, actuation, index, value):
            actuation.start_q[index] += value

    monkeypatch.setitem(FAULT_KINDS, "offset", Offset())
    fault = parse_faults(["FL_hip=offset:0.2", "FR_knee=free"])
    assert Fault.from_arrays(*fault.to_arrays()).specs() == ["FL_hip=offset:0.2", "FR_knee=free"]
    robot = make_robot("a1")
    sim = QuadrupedSim(robot, SimConfig(settle_time=0.0))
    sim.reset(fault)
    assert sim.q_hold[JOINT_NAMES.index("FL_hip")] == pytest.approx(robot.standing_pose[1] + 0.2)
    sim.close()


def test_applied_torque_is_zero_before_the_first_substep_of_an_episode():
    sim = QuadrupedSim(make_robot("a1"), SimConfig(settle_time=0.0))
    sim.reset(parse_faults(["FL_knee=free", "FR_hip=-1.0"]))  # 10 driven joints, none stepped yet
    assert np.array_equal(sim.applied_torque, np.zeros(12))
    sim.close()


def test_task_fault_of_stuck_joints_draws_table_iv_as_before():
    """Training's stuck faults are the kind's range: the same angles, in the same order, from
    the same generator as the curriculum's own draw."""
    import numpy as np

    from pipeline.world.faults import curriculum_range, task_fault

    for level in range(5):
        got = task_fault("FL_knee+HR_hip", level, np.random.default_rng(7))
        rng = np.random.default_rng(7)
        expected = []
        for joint in ("FL_knee", "HR_hip"):
            lo, hi = curriculum_range(joint, level)
            expected.append(float(lo if lo == hi else rng.uniform(lo, hi)))
        assert got.kinds == ("stuck", "stuck") and got.values == tuple(expected)


def test_every_trainable_kind_draws_inside_its_own_range():
    import numpy as np

    from pipeline.world.faults import FAULT_KINDS, task_fault, trainable_kinds

    assert set(trainable_kinds()) == {"stuck", "free", "weak", "offset"}
    rng = np.random.default_rng(0)
    for name in trainable_kinds():
        for level in range(5):
            for _ in range(20):
                fault = task_fault("HR_knee", level, rng, name)
                lo, hi = FAULT_KINDS[name].training_range("HR_knee", level)
                assert fault.kinds == (name,) and lo <= fault.values[0] <= hi
    weak = [task_fault("HR_knee", 4, rng, "weak").values[0] for _ in range(200)]
    assert min(weak) < 0.2 and max(weak) > 0.5  # the widest level spans its range


def test_a_kind_without_a_training_range_is_refused_with_the_trainable_ones(monkeypatch):
    import numpy as np
    import pytest

    from pipeline.world.faults import FAULT_KINDS, FaultError, FaultKind, task_fault

    class Untrainable(FaultKind):
        name, value_help = "untrainable", "a value"

        def apply(self, actuation, index, value):
            pass

    monkeypatch.setitem(FAULT_KINDS, "untrainable", Untrainable())
    with pytest.raises(FaultError, match="declares no training range"):
        task_fault("FL_knee", 0, np.random.default_rng(0), "untrainable")
    with pytest.raises(FaultError, match="valid choices: stuck, free, weak"):
        task_fault("FL_knee", 0, np.random.default_rng(0), "rusty")


def test_a_fault_with_onset_strikes_mid_episode_and_locks_where_the_joint_is():
    """Before onset the joint follows its command; at onset it stops at the angle it has then
    (not the fault's stated one) and holds it; the other joints keep moving."""
    robot = make_robot("a1")
    sim = QuadrupedSim(robot, SimConfig(settle_time=0.05))
    knee = JOINT_NAMES.index("FL_knee")
    sim.reset(parse_stuck(["FL_knee=2.4"]), onset=0.3)
    assert not sim.locked.any() and sim.onset_step is None
    angles = []
    for k in range(40):
        command = np.array(robot.standing_pose) + 0.3 * np.sin(k / 3.0)  # every joint moves
        angles.append(sim.step(command)[keys.JOINT_POS][knee])
    onset = sim.onset_step
    assert onset == 15  # the first 50 Hz step at or after 0.3 s
    assert np.ptp(angles[:onset]) > 0.2  # healthy before: the knee followed its command
    struck = sim.fault.values[0]
    assert sim.fault.kinds == ("stuck",) and abs(struck - 2.4) > 0.2  # locked where it was
    # Checked from the onset step itself: the lock strikes as step ``onset`` begins, at the angle
    # the step before recorded, and every recorded angle from there on is that angle; a lock one
    # step late would hold angles[onset] and leave angles[onset - 1] off it.
    assert struck == pytest.approx(angles[onset - 1], abs=1e-9)
    assert np.max(np.abs(np.array(angles[onset - 1:]) - struck)) < 1e-3
    assert abs(angles[onset - 2] - struck) > 1e-3  # still moving one step earlier
    assert sim.episode_fault.values == (2.4,)


def test_without_onset_the_fault_is_there_from_the_start():
    robot = make_robot("a1")
    sim = QuadrupedSim(robot, SimConfig(settle_time=0.05))
    sim.reset(parse_stuck(["FL_knee=2.0"]))
    assert sim.locked[JOINT_NAMES.index("FL_knee")] and sim.onset_step is None
    sim.step(np.array(robot.standing_pose))
    assert sim.onset_step is None and sim.fault.values == (2.0,)


def test_rollout_with_onset_records_the_onset_and_the_fault_as_it_struck(tmp_path):
    import json

    from pipeline import rollout

    out = tmp_path / "onset"
    assert rollout.main(["--policy", "ref-only", "--stuck", "HR_knee=2.1", "--onset", "1", "--seconds", "2",
                         "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["onset_step"] == 50 and metrics["onset_seconds"] == 1.0
    (struck,) = metrics["struck"]
    assert struck.startswith("HR_knee=") and struck != "HR_knee=2.1"  # where it was, not the stated angle
    assert metrics["stuck_max_error"] < 0.02
    data = np.load(out / "rollout.npz")
    assert int(data["onset_step"]) == 50
    knee = data["q"][:, JOINT_NAMES.index("HR_knee")]
    assert np.ptp(knee[:50]) > 0.2 and np.ptp(knee[52:]) < 0.04


def test_onset_lock_stated_drives_the_joint_to_the_faults_angle():
    robot = make_robot("a1")
    sim = QuadrupedSim(robot, SimConfig(settle_time=0.05))
    knee = JOINT_NAMES.index("FL_knee")
    sim.reset(parse_stuck(["FL_knee=2.2"]), onset=0.2, onset_lock="stated")
    for _ in range(40):
        state = sim.step(np.array(robot.standing_pose))
    assert sim.fault.values == (2.2,) and abs(state[keys.JOINT_POS][knee] - 2.2) < 0.02
    with pytest.raises(ValueError, match="valid: current, stated"):
        sim.reset(parse_stuck(["FL_knee=2.2"]), onset=0.2, onset_lock="later")
