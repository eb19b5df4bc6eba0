"""Stuck-motor faults: parsing, validation, task sets and the curriculum of Table IV."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.robots import JOINT_NAMES, LEGS, NUM_JOINTS, RobotSpec

MAX_STUCK = 6
"""Section IV-E2: with 12 actuators and 6 DoF, at most 6 joints may be stuck."""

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


class FaultError(ValueError):
    """A fault description is invalid; the message names the valid choices."""


@dataclass(frozen=True)
class Fault:
    """Which joints are stuck and at which angle (paper convention, rad)."""

    joints: tuple[str, ...] = ()
    angles: tuple[float, ...] = ()

    @property
    def mask(self) -> np.ndarray:
        m = np.zeros(NUM_JOINTS, dtype=bool)
        for j in self.joints:
            m[JOINT_NAMES.index(j)] = True
        return m

    @property
    def angle_vector(self) -> np.ndarray:
        a = np.zeros(NUM_JOINTS)
        for j, v in zip(self.joints, self.angles):
            a[JOINT_NAMES.index(j)] = v
        return a

    @property
    def injured_legs(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(j.split("_")[0] for j in self.joints))

    def as_dict(self) -> dict[str, float]:
        return dict(zip(self.joints, (float(a) for a in self.angles)))


def joint_kind(joint: str) -> str:
    return joint.split("_")[1]


def check_joint(joint: str) -> str:
    if joint not in JOINT_NAMES:
        raise FaultError(f"unknown joint {joint!r}; valid choices: {' '.join(JOINT_NAMES)}")
    return joint


def make_fault(items: dict[str, float], robot: RobotSpec | None = None) -> Fault:
    """Validate joints, count and (when a robot is given) joint limits."""
    if len(items) > MAX_STUCK:
        raise FaultError(f"{len(items)} stuck joints given; at most {MAX_STUCK} may be stuck")
    for joint, angle in items.items():
        check_joint(joint)
        if robot is not None:
            i = JOINT_NAMES.index(joint)
            lo, hi = robot.joint_lower[i], robot.joint_upper[i]
            if not lo <= angle <= hi:
                raise FaultError(
                    f"angle {angle} for {joint} is outside {robot.name}'s limits "
                    f"[{lo:.3f}, {hi:.3f}] rad"
                )
    return Fault(tuple(items), tuple(float(a) for a in items.values()))


def parse_stuck(specs: list[str], robot: RobotSpec | None = None) -> Fault:
    """Parse ``["FL_knee=1.8", ...]`` into a validated fault."""
    items: dict[str, float] = {}
    for spec in specs:
        joint, sep, value = spec.partition("=")
        if not sep:
            raise FaultError(f"stuck joint {spec!r} must read JOINT=ANGLE, e.g. FL_knee=1.8")
        check_joint(joint)
        try:
            items[joint] = float(value)
        except ValueError:
            raise FaultError(f"angle {value!r} for {joint} is not a number (rad)") from None
        if not np.isfinite(items[joint]):
            raise FaultError(f"angle {value!r} for {joint} is not a finite number (rad)")
    return make_fault(items, robot)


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
