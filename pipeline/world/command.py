"""How a policy's action becomes the joint command q*: one function per action meaning.

Every writer of a command uses these (the TorchRL transforms, the gymnasium env, the
deploy loop and the inference table), on numpy arrays or torch tensors alike (both
have ``.clip``), so "reference plus bounded residual" is written once.
"""

from __future__ import annotations

import numpy as np

from pipeline.world.gait import inverse_kinematics
from pipeline.world.robots import RobotSpec

DEFAULT_RESIDUAL_BOUND = 0.15
"""Largest joint residual per joint (rad) when nothing else is said. The paper gives none;
0.15 was chosen on the training reward (docs/reproduction.md, decision 10). The ablations set
their own (NoRef 0.8 rad, Foothold 0.04 m) in their recipes."""


def compose_command(reference, residual, bound: float):
    """q* = a' + clip(a, -b, b): the RAG's (or the standing pose's) reference plus the residual."""
    return residual.clip(-bound, bound) + reference


def compose_foothold(foot_targets: np.ndarray, offsets: np.ndarray, bound: float,
                     robot: RobotSpec) -> np.ndarray:
    """q* = IK(p_ref + clip(a, -b, b)): foot targets (4, 3) moved by bounded offsets (m)."""
    return inverse_kinematics(foot_targets + offsets.clip(-bound, bound), robot)
