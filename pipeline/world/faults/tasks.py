"""Task sets, a training episode's fault (``task_fault``), Fig. 3's evaluation cases and the
reference-leg rule. Table IV's curriculum is the stuck kind's training range (``stuck.py``)."""

from __future__ import annotations

import itertools

import numpy as np

from pipeline.world.faults.base import NUM_LEVELS, FaultError
from pipeline.world.faults.fault import MAX_STUCK, STUCK, Fault, make_fault
from pipeline.world.faults.registry import FAULT_KINDS
from pipeline.world.robots import JOINT_NAMES, LEGS

FORWARD_TRAIN = ("FL_hip", "FL_knee", "FR_hip", "FR_knee")
FORWARD_TEST = ("HL_hip", "HL_knee", "HR_hip", "HR_knee")
FORWARD_TASKS = FORWARD_TRAIN + FORWARD_TEST
DIAGONAL_TASKS = JOINT_NAMES
TASK_SEPARATOR = "+"
"""A task of several stuck joints is their names joined by it: ``FL_hip+HR_knee``."""
COMBO_TRAIN, COMBO_TEST = 8, 8
"""Fig. 11's k-joint experiments: training and held-out task combinations per k."""
COMBO_SEED = 0
"""The combinations are drawn once, with this seed, for every training seed of a k."""

# Fig. 3's two evaluation cases (READING-NOTES): the standing pose, and a bent one.
CASES = {
    "one": {"ab": 0.0, "hip": -0.9, "knee": 1.8},
    "two": {"ab": 0.1, "hip": -1.2, "knee": 2.1},
}

# The forward experiment's validation cases: its training joints at angles that neither Fig. 3's
# cases nor Table IV's level 0 (case one's angles) hold, between Fig. 3's and inside the training
# range (hips -0.75 and -1.05 from level 2, knee 1.95 from level 2, 2.25 at level 4), so settings
# are chosen on the training joints at angles no evaluation uses, never on the test legs or Fig. 3's
# cells. (The ab angles do not act: the forward tasks' joints are hips and knees.)
VALIDATION_CASES = {
    "val_a": {"ab": 0.05, "hip": -0.75, "knee": 1.95},
    "val_b": {"ab": -0.05, "hip": -1.05, "knee": 2.25},
}


KIND_SEPARATOR = "@"
"""A task's joint may name its own fault kind: ``FL_knee@offset`` (an experiment of several kinds);
a joint without one fails as the run's ``fault_kind`` (stuck by default)."""


def task_joints(task: str) -> tuple[str, ...]:
    """The faulty joints of a task name (``FL_knee``, ``FL_hip+HR_knee`` or ``FL_knee@offset``)."""
    return tuple(part.split(KIND_SEPARATOR)[0] for part in task.split(TASK_SEPARATOR))


def task_kinds(task: str, default: str = STUCK) -> tuple[str, ...]:
    """Each joint's fault kind: the one the task names (``FL_knee@weak``), else ``default``."""
    kinds = []
    for part in task.split(TASK_SEPARATOR):
        joint, _, kind = part.partition(KIND_SEPARATOR)
        kind = kind or default
        if kind not in FAULT_KINDS:
            raise FaultError(f"unknown fault kind {kind!r} in task {task!r}; valid choices: "
                             f"{', '.join(FAULT_KINDS)}")
        kinds.append(kind)
    return tuple(kinds)


def task_name(joints) -> str:
    return TASK_SEPARATOR.join(joints)


def task_leg(task: str) -> str:
    """The recognizer's label of a task: the leg of its first stuck joint (joints in
    ``JOINT_NAMES`` order, so the first injured leg of FL, FR, HL, HR)."""
    return task_joints(task)[0].split("_")[0]


def task_legs(task: str) -> tuple[str, ...]:
    """Every injured leg of a task (what a training robot's reference leg avoids)."""
    return tuple(dict.fromkeys(j.split("_")[0] for j in task_joints(task)))


def combo_splits(k: int, n_train: int = COMBO_TRAIN, n_test: int = COMBO_TEST,
                 seed: int = COMBO_SEED) -> dict[str, tuple[str, ...]]:
    """Fig. 11's tasks of ``k`` stuck joints: all C(12, k) sets of distinct joints, shuffled
    once with ``seed``; the first ``n_train`` train, the next ``n_test`` are held out (for
    k = 1, 8 train and the other 4 test). Joints within a task in ``JOINT_NAMES`` order."""
    if not 1 <= k <= MAX_STUCK:
        raise FaultError(f"{k} stuck joints asked for; valid: 1..{MAX_STUCK}")
    combos = list(itertools.combinations(JOINT_NAMES, k))
    order = np.random.default_rng(seed).permutation(len(combos))
    drawn = [task_name(combos[i]) for i in order[:n_train + n_test]]
    return {"train": tuple(drawn[:n_train]), "test": tuple(drawn[n_train:])}


def pair_tasks() -> tuple[str, ...]:
    """Fig. 12's 66 pairs of distinct joints."""
    return tuple(task_name(c) for c in itertools.combinations(JOINT_NAMES, 2))


def joint_kind(joint: str) -> str:
    return joint.split("_")[1]


def sample_angle(joint: str, level: int, rng: np.random.Generator) -> float:
    """A stuck angle of ``joint`` from Table IV's ``level``."""
    return FAULT_KINDS[STUCK].training_value(joint, level, rng)


def task_fault(task: str | tuple[str, ...], level: int, rng: np.random.Generator,
               kind: str = STUCK) -> Fault:
    """A training episode's fault: every joint of ``task`` failing as ``kind``, each value drawn
    from the kind's range at curriculum ``level`` (``FaultKind.training_range``), joint after
    joint."""
    if kind not in FAULT_KINDS:
        raise FaultError(f"unknown fault kind {kind!r}; valid choices: {', '.join(FAULT_KINDS)}")
    joints = task_joints(task) if isinstance(task, str) else tuple(task)
    kinds = task_kinds(task, kind) if isinstance(task, str) else (kind,) * len(joints)
    values = tuple(FAULT_KINDS[k].training_value(j, level, rng) for j, k in zip(joints, kinds))
    return Fault(joints, values, kinds)


def level_for_progress(progress: float) -> int:
    """Section IV-A2: level k during the k-th fifth of training."""
    return int(np.clip(np.floor(progress * NUM_LEVELS), 0, NUM_LEVELS - 1))


def case_fault(task: str | tuple[str, ...], case: str, cases: dict | None = None) -> Fault:
    """The Fig. 3 case ``one`` or ``two`` (or a case of ``cases``, e.g. ``VALIDATION_CASES``) for a
    task's joints (a task name, or its joints). A case gives each joint type's value
    (``{"ab": .., "hip": .., "knee": ..}``: stuck angles), or per fault kind each joint type's value
    (``{"offset": {"ab": .., ...}, ...}``) for the tasks whose joints name their kind."""
    cases = CASES if cases is None else cases
    if case not in cases:
        raise FaultError(f"unknown case {case!r}; valid choices: {', '.join(cases)}")
    joints = task_joints(task) if isinstance(task, str) else tuple(task)
    kinds = task_kinds(task) if isinstance(task, str) else (STUCK,) * len(joints)
    values = cases[case]
    items = {}
    for joint, kind in zip(joints, kinds):
        by_kind = values.get(kind) if isinstance(values.get(kind), dict) else None
        if by_kind is None and kind != STUCK:
            raise FaultError(f"case {case!r} gives no {kind} values for {joint}; valid: a case with a "
                             f"{kind!r} entry of joint-type values")
        table = by_kind if by_kind is not None else values
        items[joint] = (kind, table[joint_kind(joint)])
    return make_fault(items)


def reference_leg_avoiding(hurt, preferred: tuple[str, ...] = LEGS) -> str:
    """The first leg in ``preferred`` not in ``hurt`` (the first preferred if every leg is)."""
    hurt = set(hurt)
    return next((leg for leg in preferred if leg not in hurt), preferred[0])


def uninjured_reference_leg(fault: Fault, preferred: tuple[str, ...] = LEGS) -> str:
    """The first leg in ``preferred`` without a stuck joint (FL if every leg is hurt)."""
    return reference_leg_avoiding(fault.injured_legs, preferred)
