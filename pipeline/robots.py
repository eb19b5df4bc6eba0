"""Robot specs: a robot states only what differs from the defaults.

Every public angle uses the paper's convention, which is Lite3's URDF convention
(standing: ab 0, hip -0.9, knee 1.8). ``joint_sign`` maps it to a URDF:
``q_urdf = joint_sign * q_paper``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
import pybullet_data

LEGS = ("FL", "FR", "HL", "HR")
JOINT_KINDS = ("ab", "hip", "knee")
JOINT_NAMES = tuple(f"{leg}_{kind}" for leg in LEGS for kind in JOINT_KINDS)
NUM_JOINTS = len(JOINT_NAMES)
# +1 for left legs: the abduction offset points to +y in the base frame.
LEG_SIDE = np.array([1.0, -1.0, 1.0, -1.0])
STANDING_POSE = np.tile([0.0, -0.9, 1.8], 4)

LITE3_ENV_VAR = "LITE3_URDF"


class RobotError(ValueError):
    """A robot or its URDF cannot be used; the message names the valid choices."""


@dataclass(frozen=True)
class RobotSpec:
    """What a simulator, the gait and the IK need to know of one quadruped."""

    name: str
    urdf: str
    urdf_joint_names: tuple[str, ...]
    """URDF joint name for each public joint, in ``JOINT_NAMES`` order."""
    foot_links: tuple[str, ...]
    """URDF link name of each foot, in ``LEGS`` order."""
    joint_sign: np.ndarray
    """Per joint: ``q_urdf = joint_sign * q_paper``."""
    joint_lower: np.ndarray
    """Lower joint limits, paper convention (rad)."""
    joint_upper: np.ndarray
    torque_limit: np.ndarray
    """Per joint, N m."""
    hip_offsets: np.ndarray
    """(4, 3) position of each abduction joint in the base frame (m)."""
    ab_offset: float
    """Lateral distance from the abduction axis to the thigh plane (m)."""
    thigh_length: float
    shank_length: float
    foot_radius: float
    kp: float = 150.0
    kd: float = 3.0
    standing_pose: np.ndarray = field(default_factory=lambda: STANDING_POSE.copy())
    base_height: float = 0.30
    """Spawn height of the base (m); the robot settles from there."""
    base_link_names: tuple[str, ...] = ()
    """Links whose ground contact ends an episode (the trunk is always one)."""

    def to_urdf(self, q_paper: np.ndarray) -> np.ndarray:
        return self.joint_sign * q_paper

    def to_paper(self, q_urdf: np.ndarray) -> np.ndarray:
        return self.joint_sign * q_urdf


def _tile(values) -> np.ndarray:
    return np.tile(np.asarray(values, dtype=np.float64), 4)


def _hips(x: float, y: float) -> np.ndarray:
    return np.array([[x, y, 0.0], [x, -y, 0.0], [-x, y, 0.0], [-x, -y, 0.0]])


def a1() -> RobotSpec:
    # A1's joint axes are +x, +y, +y where Lite3's are -x, -y, -y: every angle is negated.
    names = {"FL": "FL", "FR": "FR", "HL": "RL", "HR": "RR"}
    kinds = {"ab": "hip_joint", "hip": "upper_joint", "knee": "lower_joint"}
    urdf_names = tuple(f"{names[leg]}_{kinds[k]}" for leg in LEGS for k in JOINT_KINDS)
    # URDF limits negated into the paper convention (A1 hip: -1.047..4.189, knee: -2.697..-0.916).
    return RobotSpec(
        name="a1",
        urdf=os.path.join(pybullet_data.getDataPath(), "a1", "a1.urdf"),
        urdf_joint_names=urdf_names,
        foot_links=tuple(f"{names[leg]}_toe" for leg in LEGS),
        joint_sign=-np.ones(12),
        joint_lower=_tile([-0.803, -4.189, 0.916]),
        joint_upper=_tile([0.803, 1.047, 2.697]),
        torque_limit=_tile([20.0, 55.0, 55.0]),
        hip_offsets=_hips(0.183, 0.047),
        ab_offset=0.085,
        thigh_length=0.2,
        shank_length=0.2,
        foot_radius=0.02,
        base_height=0.30,
        base_link_names=("trunk", "imu_link"),
    )


def lite3(urdf: str | None = None) -> RobotSpec:
    path = urdf or os.environ.get(LITE3_ENV_VAR)
    if not path:
        raise RobotError(
            f"robot lite3 needs its URDF: pass --urdf PATH or set {LITE3_ENV_VAR} "
            "(the project does not ship it)"
        )
    if not os.path.isfile(path):
        raise RobotError(f"lite3 URDF not found: {path} (pass --urdf PATH or set {LITE3_ENV_VAR})")
    kinds = {"ab": "HipX_joint", "hip": "HipY_joint", "knee": "Knee_joint"}
    return RobotSpec(
        name="lite3",
        urdf=path,
        urdf_joint_names=tuple(f"{leg}_{kinds[k]}" for leg in LEGS for k in JOINT_KINDS),
        foot_links=tuple(f"{leg}_FOOT" for leg in LEGS),
        joint_sign=np.ones(12),
        joint_lower=_tile([-0.523, -2.67, 0.524]),
        joint_upper=_tile([0.523, 0.314, 2.792]),
        torque_limit=_tile([24.0, 24.0, 36.0]),
        hip_offsets=_hips(0.1745, 0.062),
        ab_offset=0.097,
        thigh_length=0.2,
        shank_length=0.21,
        foot_radius=0.022,
        base_height=0.32,
        base_link_names=("TORSO",),
    )


ROBOTS = {"a1": a1, "lite3": lite3}


def make_robot(name: str, urdf: str | None = None) -> RobotSpec:
    """Build a spec by name; ``urdf`` overrides the URDF path (required for lite3)."""
    if name not in ROBOTS:
        raise RobotError(f"unknown robot {name!r}; valid choices: {', '.join(ROBOTS)}")
    if name == "lite3":
        return lite3(urdf)
    spec = ROBOTS[name]()
    if urdf is not None:
        if not os.path.isfile(urdf):
            raise RobotError(f"URDF not found: {urdf}")
        spec = RobotSpec(**{**spec.__dict__, "urdf": urdf})
    return spec
