"""StandingResidual: the action is a residual over the standing pose (NoRef ablation).

``q* = q_init + a`` with q_init the standing pose (section IV-B, NoRef+MetaRL): the
policy must make the whole gait itself. ``q_ref`` is written as q_init every step so
the data layout matches ``RAGResidual``'s.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import Transform

from pipeline.world import keys
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND, compose_command
from pipeline.world.robots import RobotSpec


class StandingResidual(Transform):
    def __init__(self, out_key: str = keys.Q_REF, action_key: str = keys.ACTION, *, robot: RobotSpec,
                 bound: float = DEFAULT_RESIDUAL_BOUND):
        super().__init__(in_keys=[], out_keys=[out_key], in_keys_inv=[action_key], out_keys_inv=[action_key])
        if bound <= 0:
            raise ValueError(f"residual bound must be positive, got {bound}")
        self.bound = float(bound)
        self.register_buffer("q_init", torch.as_tensor(robot.standing_pose, dtype=torch.float32))

    def _reference(self, tensordict: TensorDictBase) -> torch.Tensor:
        return self.q_init.expand(*tensordict.batch_size, -1).clone()

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return tensordict_reset.set(self.out_keys[0], self._reference(tensordict_reset))

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        return next_tensordict.set(self.out_keys[0], self._reference(next_tensordict))

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        key = self.in_keys_inv[0]
        return tensordict.set(key, compose_command(self.q_init, tensordict.get(key), self.bound))

    def transform_action_spec(self, action_spec: Composite) -> Composite:
        inner = action_spec[self.in_keys_inv[0]]
        action_spec[self.in_keys_inv[0]] = Bounded(low=-self.bound, high=self.bound, shape=inner.shape,
                                                   dtype=inner.dtype, device=inner.device)
        return action_spec

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        observation_spec[self.out_keys[0]] = Unbounded(shape=(*observation_spec.shape, 12),
                                                       dtype=torch.float32, device=observation_spec.device)
        return observation_spec
