"""DeepRobotics Lite3, the paper's robot. Its URDF is not vendored: ``--urdf`` or ``$LITE3_URDF``."""

from __future__ import annotations

import os

import numpy as np

from pipeline.world.robots.spec import (
    JOINT_KINDS,
    LEGS,
    LITE3_ENV_VAR,
    RobotError,
    RobotSpec,
    hip_offsets,
    tiled,
)


def lite3(urdf: str | None = None) -> RobotSpec:
    """DeepRobotics Lite3, the paper's robot; its URDF is not shipped (``urdf`` or ``$LITE3_URDF``)."""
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
        joint_lower=tiled([-0.523, -2.67, 0.524]),
        joint_upper=tiled([0.523, 0.314, 2.792]),
        torque_limit=tiled([24.0, 24.0, 36.0]),
        hip_offsets=hip_offsets(0.1745, 0.062),
        ab_offset=0.097,
        thigh_length=0.2,
        shank_length=0.21,
        foot_radius=0.022,
        base_height=0.32,
        base_link_names=("TORSO",),
        # The contact solver stops once its residual is below 1e-4 (PyBullet's default, 1e-7,
        # ran every one of its 50 iterations on Lite3's ~5 ground contacts): 0.55x -> 0.74x of
        # A1's sim steps/s, Ref-Only trot metrics unchanged (docs/benchmarks.md, "Lite3's step cost").
        solver=(("solverResidualThreshold", 1e-4),),
    )
