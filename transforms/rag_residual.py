"""RAGResidual: the policy's action becomes a residual over the RAG's command.

``q* = a + a'`` (section III-C): the transform keeps the closed-loop reference
action generator (``pipeline.world.gait.ReferenceGait``), writes its reference command
``q_ref`` into every state, and on the way in adds the clipped residual to it.
"""

from __future__ import annotations

import copy

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import Transform

from pipeline.world import keys
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND, compose_command
from pipeline.world.gait import ReferenceGait
from transforms.reset import reset_mask


class RAGResidual(Transform):
    """Residual joint-space action over the RAG; the reference leg is settable at run time.

    ``gait`` is a template: the transform keeps one copy per robot of the parent's batch.
    """

    def __init__(self, contact_key: str = keys.FOOT_CONTACT, out_key: str = keys.Q_REF,
                 action_key: str = keys.ACTION, *, gait: ReferenceGait,
                 bound: float = DEFAULT_RESIDUAL_BOUND):
        super().__init__(in_keys=[contact_key], out_keys=[out_key],
                         in_keys_inv=[action_key], out_keys_inv=[action_key])
        if bound <= 0:
            raise ValueError(f"residual bound must be positive, got {bound}")
        self.gait, self.bound = gait, float(bound)
        self.gaits: list[ReferenceGait] = []

    def _ensure_gaits(self) -> list[ReferenceGait]:
        n = self.parent.batch_size.numel()
        if len(self.gaits) != n:
            self.gaits = [copy.deepcopy(self.gait) for _ in range(n)]
        return self.gaits

    def set_reference_leg(self, leg: str, index: int | None = None) -> None:
        """Switch the reference leg of every robot, or of robot ``index`` only."""
        if index is None:  # the template too, so robots added later follow
            self.gait.set_reference_leg(leg)
        for i, gait in enumerate(self._ensure_gaits()):
            if index is None or i == index:
                gait.set_reference_leg(leg)

    @property
    def reference_legs(self) -> list[str]:
        return [g.ref_leg for g in self._ensure_gaits()]

    def _reference(self) -> torch.Tensor:
        q = np.stack([g.command() for g in self.gaits]).astype(np.float32)
        return torch.from_numpy(q).reshape(*self.parent.batch_size, -1)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        gaits = self._ensure_gaits()
        for i in np.flatnonzero(reset_mask(tensordict, len(gaits))):
            gaits[i].reset()
        tensordict_reset.set(self.out_keys[0], self._reference())
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        contacts = next_tensordict.get(self.in_keys[0]).reshape(len(self.gaits), -1).numpy()
        for gait, contact in zip(self._ensure_gaits(), contacts):
            gait.update(contact)
        next_tensordict.set(self.out_keys[0], self._reference())
        return next_tensordict

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        key = self.in_keys_inv[0]
        return tensordict.set(key, compose_command(tensordict.get(self.out_keys[0]), tensordict.get(key),
                                                   self.bound))

    def transform_action_spec(self, action_spec: Composite) -> Composite:
        inner = action_spec[self.in_keys_inv[0]]
        action_spec[self.in_keys_inv[0]] = Bounded(
            low=-self.bound, high=self.bound, shape=inner.shape, dtype=inner.dtype,
            device=inner.device)
        return action_spec

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        observation_spec[self.out_keys[0]] = Unbounded(shape=(*observation_spec.shape, 12),
                                                       dtype=torch.float32,
                                                       device=observation_spec.device)
        return observation_spec

