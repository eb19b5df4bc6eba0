"""Task sets, the curriculum of Table IV, Fig. 3's evaluation cases and the reference-leg rule."""

from __future__ import annotations

import numpy as np

from pipeline.world.faults.base import FaultError
from pipeline.world.faults.fault import Fault, make_fault
from pipeline.world.robots import JOINT_NAMES, LEGS

FORWARD_TRAIN = ("FL_hip", "FL_knee", "FR_hip", "FR_knee")
FORWARD_TEST = ("HL_hip", "HL_knee", "HR_hip", "HR_knee")
FORWARD_TASKS = FORWARD_TRAIN + FORWARD_TEST
DIAGONAL_TASKS = JOINT_NAMES

# Table IV: per joint kind and level, a fixed angle or a (low, high) range.
CURRICULUM = {
    "ab": (0.0, (-0.1, 0.1), (-0.15, 0.15), (-0.2, 0.2), (-0.3, 0.2)),
    "hip": (-0.9, (-1.0, -0.8), (-1.1, -0.7), (-1.2, -0.6), (-1.4, -0.6)),
    "knee": (1.8, (1.7, 1.9), (1.7, 2.0), (1.7, 2.2), (1.7, 2.4)),
}
NUM_LEVELS = 5

# Fig. 3's two evaluation cases (READING-NOTES): the standing pose, and a bent one.
CASES = {
    "one": {"ab": 0.0, "hip": -0.9, "knee": 1.8},
    "two": {"ab": 0.1, "hip": -1.2, "knee": 2.1},
}


def joint_kind(joint: str) -> str:
    return joint.split("_")[1]


def curriculum_range(joint: str, level: int) -> tuple[float, float]:
    if not 0 <= level < NUM_LEVELS:
        raise FaultError(f"curriculum level {level} is invalid; valid choices: 0..{NUM_LEVELS - 1}")
    v = CURRICULUM[joint_kind(joint)][level]
    return (v, v) if isinstance(v, float) else v


def sample_angle(joint: str, level: int, rng: np.random.Generator) -> float:
    lo, hi = curriculum_range(joint, level)
    return float(lo if lo == hi else rng.uniform(lo, hi))


def level_for_progress(progress: float) -> int:
    """Section IV-A2: level k during the k-th fifth of training."""
    return int(np.clip(np.floor(progress * NUM_LEVELS), 0, NUM_LEVELS - 1))


def case_fault(joints: tuple[str, ...], case: str) -> Fault:
    """The Fig. 3 case ``one`` or ``two`` for the given joints."""
    if case not in CASES:
        raise FaultError(f"unknown case {case!r}; valid choices: {', '.join(CASES)}")
    return make_fault({j: CASES[case][joint_kind(j)] for j in joints})


def reference_leg_avoiding(hurt, preferred: tuple[str, ...] = LEGS) -> str:
    """The first leg in ``preferred`` not in ``hurt`` (the first preferred if every leg is)."""
    hurt = set(hurt)
    return next((leg for leg in preferred if leg not in hurt), preferred[0])


def uninjured_reference_leg(fault: Fault, preferred: tuple[str, ...] = LEGS) -> str:
    """The first leg in ``preferred`` without a stuck joint (FL if every leg is hurt)."""
    return reference_leg_avoiding(fault.injured_legs, preferred)
