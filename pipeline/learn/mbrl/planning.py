"""MPC over a learned model with TorchRL's planners: the model as a ``ModelBasedEnvBase`` and
the reward the planner can score from a predicted state.

The planner's state is what the robot observes, the actor's (noisy) 37-dim state, plus the
RAG's reference command q_ref (12): the model predicts both, since q_ref over the horizon
depends on the closed-loop gait it cannot see otherwise (paper decision 22). Its action is
the same RAG residual as every other method's, in units of the bound ([-1, 1], so that
``CEMPlanner``'s N(0, 1) first proposal covers it; the controller scales it back).
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictSequential
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs.model_based import ModelBasedEnvBase
from torchrl.modules.planners import CEMPlanner

from pipeline.world import keys
from pipeline.world.rewards import WEIGHTS

PLAN_STATE = "plan_state"
"""[observation_actor (37), q_ref (12)]: the state the model predicts."""
COND = "plan_cond"
"""The method's per-robot conditioning (FADM's damage features, ReBAL's hidden state)."""
OBS_DIM, QREF_DIM, ACTION_DIM = keys.STATE_DIM, 12, 12
STATE_DIM = OBS_DIM + QREF_DIM
_VEL, _RPY, _CONTACT = slice(0, 3), slice(3, 6), slice(OBS_DIM - 4, OBS_DIM)
MAX_TILT = 0.8
"""A predicted roll or pitch beyond this ends the imagined episode (the sim's fall rule)."""


def plan_state(td: TensorDictBase, nested: tuple = ()) -> torch.Tensor:
    """The planner's state from what the robot observes (never the fault's keys)."""
    return torch.cat([td[(*nested, keys.OBSERVATION_ACTOR)], td[(*nested, keys.Q_REF)]], -1)


def planning_reward(state: torch.Tensor, target_vel: torch.Tensor) -> torch.Tensor:
    """Table I's terms that a predicted state determines, weighted as in the env: r1 (the
    planar velocity in the world frame, from the body-frame velocity and roll, pitch, yaw;
    target yaw 0), r2 (roll and pitch) and r6 (feet in the air, from the predicted contacts).
    r3 (feet velocities), r4 (energy) and r5 (body contacts) need quantities the state
    lacks and are left out (paper decision 23). [..., STATE_DIM] -> [..., 1]."""
    v, rpy = state[..., _VEL], state[..., _RPY]
    roll, pitch, yaw = rpy.unbind(-1)
    cr, sr, cp, sp, cy, sy = roll.cos(), roll.sin(), pitch.cos(), pitch.sin(), yaw.cos(), yaw.sin()
    # First two rows of R = Rz(yaw) Ry(pitch) Rx(roll) times the body-frame velocity.
    vx = cy * cp * v[..., 0] + (cy * sp * sr - sy * cr) * v[..., 1] + (cy * sp * cr + sy * sr) * v[..., 2]
    vy = sy * cp * v[..., 0] + (sy * sp * sr + cy * cr) * v[..., 1] + (sy * sp * cr - cy * sr) * v[..., 2]
    yaw_err = torch.atan2(torch.sin(-yaw), torch.cos(-yaw))
    r1 = (1 - torch.tanh(yaw_err ** 2)) * torch.exp(-5 * ((target_vel[..., 0] - vx) ** 2
                                                          + (target_vel[..., 1] - vy) ** 2))
    r2 = 1 - torch.tanh((2.0 * torch.hypot(roll, pitch)) ** 2)
    r6 = ((1 - state[..., _CONTACT].clamp(0, 1)).sum(-1) - 2).clamp_min(0)
    return (WEIGHTS[0] * r1 + WEIGHTS[1] * r2 + WEIGHTS[5] * r6).unsqueeze(-1)


def predicted_fall(state: torch.Tensor) -> torch.Tensor:
    return (state[..., _RPY][..., :2].abs() > MAX_TILT).any(-1, keepdim=True)


class _Reward(torch.nn.Module):
    def forward(self, state, target_vel):
        return planning_reward(state, target_vel), predicted_fall(state)


class LearnedModelEnv(ModelBasedEnvBase):
    """The learned dynamics as a TorchRL env for ``CEMPlanner``: ``step`` maps (plan_state,
    action) to the predicted plan_state, scored by ``planning_reward``; a predicted fall is
    ``done`` (the planners ignore rewards after it).

    ``transition`` is ``(state, action, cond) -> next state``; for GrBAL it holds each
    robot's adapted weights and the batch's first dimension is the robot."""

    def __init__(self, transition: torch.nn.Module, cond_dim: int = 0, batch_size=()):
        world = TensorDictSequential(
            TensorDictModule(transition, in_keys=[PLAN_STATE, keys.ACTION, COND], out_keys=[PLAN_STATE]),
            TensorDictModule(_Reward(), in_keys=[PLAN_STATE, keys.TARGET_VEL],
                             out_keys=[keys.REWARD, keys.TERMINATED]))
        super().__init__(world, batch_size=torch.Size(batch_size))
        cond_shape = (max(cond_dim, 1),)
        self.observation_spec = Composite(**{PLAN_STATE: Unbounded((STATE_DIM,)),
                                             keys.TARGET_VEL: Unbounded((2,)), COND: Unbounded(cond_shape)})
        self.state_spec = self.observation_spec.clone()
        self.action_spec = Bounded(-1.0, 1.0, shape=(ACTION_DIM,))
        self.reward_spec = Unbounded((1,))

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        out = super()._step(tensordict)
        out[keys.TARGET_VEL], out[COND] = tensordict[keys.TARGET_VEL], tensordict[COND]
        out[keys.DONE] = out[keys.TERMINATED].clone()
        return out

    def _reset(self, tensordict: TensorDictBase, **kwargs) -> TensorDictBase:
        return tensordict.clone()


def make_planner(env: LearnedModelEnv, *, horizon: int, candidates: int, iterations: int,
                 top_k: int) -> CEMPlanner:
    """TorchRL's ``CEMPlanner``; ``iterations=1, top_k=1`` is random shooting (the best of
    ``candidates`` random sequences), GrBAL's and ReBAL's planner."""
    return CEMPlanner(env, planning_horizon=horizon, optim_steps=iterations, num_candidates=candidates,
                      top_k=top_k)


def planning_input(state: torch.Tensor, target_vel: torch.Tensor, cond: torch.Tensor | None) -> TensorDict:
    """The planner's input for a batch of robots."""
    n = state.shape[0]
    cond = cond if cond is not None else torch.zeros(n, 1)
    return TensorDict({PLAN_STATE: state, keys.TARGET_VEL: target_vel, COND: cond}, batch_size=[n])
