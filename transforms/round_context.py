"""RoundContext: what a collection worker's policy needs to run Algorithm 1's round by itself."""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs import Transform

from pipeline.world import keys


class RoundContext(Transform):
    """Publishes the step's place in its round, the previous transition and the robot's index.

    A worker process collects whole rounds (``steps_per_round`` steps per robot: the
    prior-z phase, then the posterior-z phase) without asking the learner, so its policy
    must see the round's transitions to compute the posterior z mid-round. This transform
    writes, in every observation:

    - ``keys.ROUND_STEP``: the step's index within its round, counted from the env's first
      reset (the collector's batches are whole rounds, so batch and round boundaries agree);
    - ``keys.LAST_TRANSITION``: the previous step's (s, a, r, s') in ``keys.CONTEXT_PARTS``
      order. An auto-reset keeps it, so the transition that ended an episode still reaches
      the context (``s'`` is then the terminal state, as in the learner's context buffer);
    - ``keys.ROBOT``: ``robot_offset`` + the robot's index in this env, for routing
      transitions to the learner's buffers of that robot's task.
    """

    def __init__(self, *, steps_per_round: int, robot_offset: int = 0, action_dim: int = 12):
        super().__init__(in_keys=[], out_keys=[keys.ROUND_STEP, keys.LAST_TRANSITION, keys.ROBOT])
        if steps_per_round < 1:
            raise ValueError(f"steps_per_round must be >= 1, got {steps_per_round}")
        self.steps_per_round = steps_per_round
        self.robot_offset = robot_offset
        self.action_dim = action_dim
        self.step_count = 0
        self._last: torch.Tensor | None = None

    def _dim(self) -> int:
        return 2 * self.parent.full_observation_spec[keys.OBSERVATION_ACTOR].shape[-1] + self.action_dim + 1

    def _published(self, transition: torch.Tensor) -> dict:
        batch = self.parent.batch_size
        step = torch.full((*batch, 1), self.step_count % self.steps_per_round, dtype=torch.int64)
        robot = (torch.arange(batch.numel()) + self.robot_offset).reshape(*batch, 1)
        return {keys.ROUND_STEP: step, keys.LAST_TRANSITION: transition, keys.ROBOT: robot}

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        # A reset without "_reset" entries is a fresh start (the collector's first): the count
        # starts. An auto-reset of done robots (TorchRL passes "_reset") leaves it running.
        if tensordict is None or "_reset" not in tensordict.keys() or self._last is None:
            self.step_count = 0
            self._last = torch.zeros(*self.parent.batch_size, self._dim())
        return tensordict_reset.update(self._published(self._last))

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        # Last in the stack, this transform sees the action first: the policy's own (a
        # residual), before the residual writer below turns it into a joint command in place.
        self._action = tensordict[keys.ACTION].clone()
        return tensordict

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        self.step_count += 1
        merged = TensorDict({keys.OBSERVATION_ACTOR: tensordict[keys.OBSERVATION_ACTOR],
                             keys.ACTION: self._action, keys.NEXT: next_tensordict},
                            batch_size=next_tensordict.batch_size)
        self._last = torch.cat([merged[k] for k in keys.CONTEXT_PARTS], -1)
        return next_tensordict.update(self._published(self._last))

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        shape = observation_spec.shape
        observation_spec[keys.ROUND_STEP] = Unbounded(shape=(*shape, 1), dtype=torch.int64)
        observation_spec[keys.ROBOT] = Unbounded(shape=(*shape, 1), dtype=torch.int64)
        dim = 2 * observation_spec[keys.OBSERVATION_ACTOR].shape[-1] + self.action_dim + 1
        observation_spec[keys.LAST_TRANSITION] = Unbounded(shape=(*shape, dim), dtype=torch.float32)
        return observation_spec
