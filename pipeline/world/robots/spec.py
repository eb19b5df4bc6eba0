"""What every robot spec is: ``RobotSpec``, the joint naming and the paper's angle convention.

Every public angle uses the paper's convention, which is Lite3's URDF convention
(standing: ab 0, hip -0.9, knee 1.8). ``joint_sign`` maps it to a URDF:
``q_urdf = joint_sign * q_paper``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from pipeline.world.errors import BadInput

LEGS = ("FL", "FR", "HL", "HR")
JOINT_KINDS = ("ab", "hip", "knee")
JOINT_NAMES = tuple(f"{leg}_{kind}" for leg in LEGS for kind in JOINT_KINDS)
NUM_JOINTS = len(JOINT_NAMES)
# +1 for left legs: the abduction offset points to +y in the base frame.
LEG_SIDE = np.array([1.0, -1.0, 1.0, -1.0])
STANDING_POSE = np.tile([0.0, -0.9, 1.8], 4)

LITE3_ENV_VAR = "LITE3_URDF"


class RobotError(BadInput):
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
    solver: tuple[tuple[str, float], ...] = ()
    """PyBullet engine parameters (``setPhysicsEngineParameter`` names) this robot sets
    beyond PyBullet's defaults: contact-solver settings only, never masses or geometry."""

    def to_urdf(self, q_paper: np.ndarray) -> np.ndarray:
        return self.joint_sign * q_paper

    def to_paper(self, q_urdf: np.ndarray) -> np.ndarray:
        return self.joint_sign * q_urdf


def tiled(values) -> np.ndarray:
    return np.tile(np.asarray(values, dtype=np.float64), 4)


def hip_offsets(x: float, y: float) -> np.ndarray:
    return np.array([[x, y, 0.0], [x, -y, 0.0], [-x, y, 0.0], [-x, -y, 0.0]])


def with_urdf(spec: RobotSpec, urdf: str | None) -> RobotSpec:
    """``spec`` with its URDF replaced by ``urdf`` (checked to exist); unchanged for ``None``."""
    if urdf is None:
        return spec
    if not os.path.isfile(urdf):
        raise RobotError(f"URDF not found: {urdf}")
    return RobotSpec(**{**spec.__dict__, "urdf": urdf})
