"""How a policy's action becomes the joint command q*: one function per action meaning.

Every writer of a command uses these (the TorchRL transforms, the gymnasium env, the
deploy loop and the inference table), on numpy arrays or torch tensors alike (both
have ``.clip``), so "reference plus bounded residual" is written once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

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


@dataclass(frozen=True)
class ActionMeaning:
    """What a policy's action is, in one place: the env's residual transform of the same name
    (``pipeline.envs.stack.RESIDUALS``), the deploy loop's command and what ``deploy.json`` says."""

    name: str
    description: str
    """The sentence ``deploy.json`` carries."""
    unit: str
    """The action's unit (and its bound's)."""
    compose: Callable[..., np.ndarray]
    """``compose(action (12,), *, gait, robot, bound) -> (q*, q_ref)``, each (12,) in the paper's
    convention: the command and the reference it is recorded against."""


def _joint(action, *, gait, robot, bound):
    q_ref = gait.command()
    return compose_command(q_ref, action, bound), q_ref


def _foothold(action, *, gait, robot, bound):
    return compose_foothold(gait.foot_targets(), action.reshape(4, 3), bound, robot), gait.command()


def _standing(action, *, gait, robot, bound):
    q_ref = np.asarray(robot.standing_pose, dtype=np.float64)
    return compose_command(q_ref, action, bound), q_ref


ACTION_MEANINGS: dict[str, ActionMeaning] = {m.name: m for m in (
    ActionMeaning("joint", "joint residual added to the RAG's joint command (the method)", "rad", _joint),
    ActionMeaning("foothold", "offsets of the RAG's four foot targets, then inverse kinematics "
                  "(the Foothold ablation)", "m", _foothold),
    ActionMeaning("standing", "joint residual added to the standing pose, no RAG (the NoRef ablation)",
                  "rad", _standing),
)}
"""Name -> meaning; a run's ``residual`` field names one."""
