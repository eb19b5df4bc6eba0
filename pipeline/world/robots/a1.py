"""Unitree A1 (the URDF ships with pybullet_data)."""

from __future__ import annotations

import os

import numpy as np
import pybullet_data

from pipeline.world.robots.spec import JOINT_KINDS, LEGS, RobotSpec, hip_offsets, tiled, with_urdf


def a1(urdf: str | None = None) -> RobotSpec:
    """Unitree A1, whose URDF ships with pybullet; ``urdf`` overrides it."""
    # A1's joint axes are +x, +y, +y where Lite3's are -x, -y, -y: every angle is negated.
    names = {"FL": "FL", "FR": "FR", "HL": "RL", "HR": "RR"}
    kinds = {"ab": "hip_joint", "hip": "upper_joint", "knee": "lower_joint"}
    urdf_names = tuple(f"{names[leg]}_{kinds[k]}" for leg in LEGS for k in JOINT_KINDS)
    # URDF limits negated into the paper convention (A1 hip: -1.047..4.189, knee: -2.697..-0.916).
    spec = RobotSpec(
        name="a1",
        urdf=os.path.join(pybullet_data.getDataPath(), "a1", "a1.urdf"),
        urdf_joint_names=urdf_names,
        foot_links=tuple(f"{names[leg]}_toe" for leg in LEGS),
        joint_sign=-np.ones(12),
        joint_lower=tiled([-0.803, -4.189, 0.916]),
        joint_upper=tiled([0.803, 1.047, 2.697]),
        torque_limit=tiled([20.0, 55.0, 55.0]),
        hip_offsets=hip_offsets(0.183, 0.047),
        ab_offset=0.085,
        thigh_length=0.2,
        shank_length=0.2,
        foot_radius=0.02,
        base_height=0.30,
        base_link_names=("trunk", "imu_link"),
    )
    return with_urdf(spec, urdf)
