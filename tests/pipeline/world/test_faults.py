"""Stuck-motor faults: parsing and validation, the curriculum of Table IV, the Fig. 3 cases."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.learn.tasks import validation_split
from pipeline.world.faults import (
    CASES,
    FORWARD_TEST,
    FORWARD_TRAIN,
    MAX_STUCK,
    VALIDATION_CASES,
    Fault,
    FaultError,
    case_fault,
    curriculum_range,
    level_for_progress,
    parse_stuck,
    sample_angle,
    task_fault,
    task_joints,
    task_kinds,
    task_leg,
    uninjured_reference_leg,
)
from pipeline.world.robots import JOINT_NAMES, make_robot

# -- parse_stuck --------------------------------------------------------------------------------


def test_parse_single_joint():
    fault = parse_stuck(["FL_knee=1.8"])
    i = JOINT_NAMES.index("FL_knee")
    assert np.flatnonzero(fault.mask).tolist() == [i]
    assert fault.angle_vector[i] == 1.8
    assert fault.as_dict() == {"FL_knee": 1.8}


def test_parse_several_joints():
    fault = parse_stuck(["HR_hip=-1.0", "FL_ab=0.1"])
    assert set(np.flatnonzero(fault.mask)) == {JOINT_NAMES.index("HR_hip"), JOINT_NAMES.index("FL_ab")}
    assert fault.injured_legs == ("HR", "FL")


def test_unknown_joint_names_valid_joints():
    with pytest.raises(FaultError, match="FL_kne") as err:
        parse_stuck(["FL_kne=1.8"])
    for name in JOINT_NAMES:
        assert name in str(err.value)


def test_missing_equals_sign():
    with pytest.raises(FaultError, match="JOINT=ANGLE"):
        parse_stuck(["FL_knee"])


@pytest.mark.parametrize("value", ["abc", "", "nan", "inf"])
def test_angle_must_be_a_finite_number(value):
    with pytest.raises(FaultError, match="number"):
        parse_stuck([f"FL_knee={value}"])


def test_at_most_six_stuck_joints():
    specs = [f"{name}=0.0" for name in JOINT_NAMES[: MAX_STUCK + 1]]
    with pytest.raises(FaultError, match="6"):
        parse_stuck(specs)
    assert parse_stuck(specs[:MAX_STUCK]).mask.sum() == MAX_STUCK


def test_angle_outside_robot_limits():
    robot = make_robot("a1")
    with pytest.raises(FaultError, match=r"FL_knee.*a1.*\[0\.916, 2\.697\]"):
        parse_stuck(["FL_knee=3.5"], robot)
    # Without a robot only the syntax is checked.
    assert parse_stuck(["FL_knee=3.5"]).as_dict() == {"FL_knee": 3.5}


# -- Table IV curriculum ------------------------------------------------------------------------

@pytest.mark.parametrize(("joint", "level0", "level4"), [
    ("FL_ab", 0.0, (-0.3, 0.2)),
    ("HR_hip", -0.9, (-1.4, -0.6)),
    ("FR_knee", 1.8, (1.7, 2.4)),
])
def test_curriculum_matches_table_iv(joint, level0, level4):
    assert curriculum_range(joint, 0) == (level0, level0)
    assert curriculum_range(joint, 4) == level4


def test_curriculum_level_out_of_range():
    with pytest.raises(FaultError, match="0..4"):
        curriculum_range("FL_knee", 5)
    with pytest.raises(FaultError):
        curriculum_range("FL_knee", -1)


@pytest.mark.parametrize("joint", ["FL_ab", "FL_hip", "FL_knee"])
@pytest.mark.parametrize("level", range(5))
def test_sample_angle_stays_in_range(joint, level):
    rng = np.random.default_rng(0)
    lo, hi = curriculum_range(joint, level)
    draws = np.array([sample_angle(joint, level, rng) for _ in range(500)])
    assert np.all((draws >= lo) & (draws <= hi))
    if lo < hi:  # a range is actually explored, not a single value
        assert draws.max() - draws.min() > 0.8 * (hi - lo)
    else:
        assert np.all(draws == lo)


@pytest.mark.parametrize(("progress", "level"), [
    (0.0, 0), (0.19, 0), (0.2, 1), (0.5, 2), (0.999, 4), (1.0, 4),
])
def test_level_for_progress(progress, level):
    assert level_for_progress(progress) == level


# -- Fig. 3 cases and the reference leg ---------------------------------------------------------

def test_case_angles_per_joint_kind():
    assert case_fault(("FL_ab", "FL_hip", "FL_knee"), "one").as_dict() == {
        "FL_ab": 0.0, "FL_hip": -0.9, "FL_knee": 1.8}
    assert case_fault(("HR_ab", "HR_hip", "HR_knee"), "two").as_dict() == {
        "HR_ab": 0.1, "HR_hip": -1.2, "HR_knee": 2.1}


def test_a_task_may_name_each_joints_kind_and_its_draws_and_cases_follow_it():
    task = "FL_knee@offset+HR_hip"
    assert task_joints(task) == ("FL_knee", "HR_hip") and task_leg(task) == "FL"
    assert task_kinds(task) == ("offset", "stuck") and task_kinds(task, "weak") == ("offset", "weak")
    fault = task_fault(task, 4, np.random.default_rng(0), "weak")
    assert fault.kinds == ("offset", "weak")  # the task's kind, else the run's
    assert abs(fault.values[0]) <= 0.25 and 0 < fault.values[1] < 1  # each from its kind's range
    cases = {"c": {"ab": 0.0, "hip": -0.9, "knee": 1.8, "offset": {"ab": 0.1, "hip": 0.15, "knee": -0.2}}}
    got = case_fault(task, "c", cases)
    assert (got.joints, got.kinds, got.values) == (("FL_knee", "HR_hip"), ("offset", "stuck"), (-0.2, -0.9))
    with pytest.raises(FaultError, match="gives no weak values for FL_knee"):
        case_fault("FL_knee@weak", "c", cases)
    with pytest.raises(FaultError, match="unknown fault kind 'rusty' in task"):
        task_kinds("FL_knee@rusty")
    assert case_fault("FL_knee", "one").as_dict() == {"FL_knee": 1.8}  # a plain task: Fig. 3's stuck angle


def test_unknown_case():
    with pytest.raises(FaultError, match="one, two"):
        case_fault(("FL_knee",), "three")
    with pytest.raises(FaultError, match="val_a, val_b"):
        case_fault(("FL_knee",), "one", VALIDATION_CASES)


def test_the_validation_split_is_apart_from_fig3s_cases_and_the_test_legs():
    split = validation_split("forward")
    assert split["tasks"] == list(FORWARD_TRAIN) and not set(split["tasks"]) & set(FORWARD_TEST)
    assert split["cases"].keys().isdisjoint(CASES)
    for kind in ("hip", "knee"):  # the stuck joints' kinds of the forward tasks
        fig3 = {case[kind] for case in CASES.values()} | {curriculum_range(f"FL_{kind}", 0)[0]}
        for case in split["cases"].values():
            assert case[kind] not in fig3, kind  # an angle no Fig. 3 cell nor level 0 holds
            low, high = curriculum_range(f"FL_{kind}", 4)
            assert low <= case[kind] <= high  # but one the training range reaches
    faults = [case_fault(task_joints(t), c, VALIDATION_CASES) for t in split["tasks"] for c in split["cases"]]
    assert len({f.as_dict().__repr__() for f in faults}) == 8
    assert validation_split("diagonal") is None and validation_split("stuck2") is None


@pytest.mark.parametrize(("joints", "leg"), [
    (("FL_knee",), "FR"),
    (("HR_hip",), "FL"),
    (("FL_hip", "FR_knee"), "HL"),
    ((), "FL"),
])
def test_uninjured_reference_leg(joints, leg):
    fault = Fault(joints, tuple(0.0 for _ in joints))
    assert uninjured_reference_leg(fault) == leg


# Fig. 11 and Fig. 12's task sets of several stuck joints.
@pytest.mark.parametrize("k", range(1, 7))
def test_k_joint_tasks_lock_k_distinct_joints_and_hold_their_test_combinations_out(k):
    from pipeline.world.faults import combo_splits, task_joints

    splits = combo_splits(k)
    assert len(splits["train"]) == 8 and len(splits["test"]) == (4 if k == 1 else 8)
    for task in (*splits["train"], *splits["test"]):
        joints = task_joints(task)
        assert len(joints) == k <= 6 and len(set(joints)) == k
        assert list(joints) == sorted(joints, key=JOINT_NAMES.index)
    held_out = {frozenset(task_joints(t)) for t in splits["test"]}
    assert not held_out & {frozenset(task_joints(t)) for t in splits["train"]}
    assert combo_splits(k) == splits  # drawn once: the same for every training seed


def test_more_than_six_stuck_joints_is_no_task_set():
    from pipeline.world.faults import combo_splits

    with pytest.raises(FaultError, match="valid: 1..6"):
        combo_splits(7)


def test_pairs_are_the_66_pairs_of_distinct_joints():
    from pipeline.world.faults import pair_tasks, task_joints

    pairs = pair_tasks()
    assert len(pairs) == 66 == len({frozenset(task_joints(p)) for p in pairs})
    assert all(len(set(task_joints(p))) == 2 for p in pairs)


def test_a_task_naming_a_joint_twice_is_refused():
    from transforms import FaultInjection

    with pytest.raises(FaultError, match="names a joint twice"):
        FaultInjection(tasks=["FL_hip+FL_hip"])


@pytest.mark.parametrize("task, leg, avoided", [
    ("FL_knee", "FL", "FR"), ("FL_hip+HR_knee", "FL", "FR"), ("FL_ab+FR_hip+HL_knee", "FL", "HR"),
])
def test_a_multi_joint_task_labels_its_first_leg_and_its_reference_leg_avoids_all(task, leg, avoided):
    from pipeline.world.faults import reference_leg_avoiding, task_leg, task_legs

    assert task_leg(task) == leg
    assert reference_leg_avoiding(task_legs(task)) == avoided
