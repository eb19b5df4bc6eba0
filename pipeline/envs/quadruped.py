"""The TorchRL environment: a native ``EnvBase`` over ``num_envs`` simulated robots.

Its batch is ``[num_envs]``: one process steps several PyBullet worlds, which
amortises TorchRL's per-step cost (see docs/benchmarks.md); ``ParallelEnv`` can
still spread such envs over processes. Its action is the absolute joint command
q* (paper convention); the transforms of ``transforms/`` turn it into a bounded
residual over the RAG (``RAGResidual``), lock joints at reset
(``FaultInjection``) and add the actor's noisy copy of the state
(``ObservationNoise``). A fault reaches the simulator through the reset
tensordict (``keys.FAULT_KIND`` / ``keys.FAULT_VALUE``, shape ``[num_envs, 12]``, the
encoding of ``Fault.to_arrays``); without one a robot keeps its previous fault (none at
first). The simulator holds the fault it applies; ``faults`` reads it from there.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from pipeline.world import keys
from pipeline.world.env_config import EnvConfig, onset_rng
from pipeline.world.faults import Fault
from pipeline.world.robots import NUM_JOINTS, RobotSpec
from pipeline.world.sim import make_sim
from transforms.reset import reset_mask

# Float entries the env emits every step, with their sizes; the first ones are the
# 37-dim state, so ``observation`` is a view of the same buffer.
_FLOAT_ENTRIES = keys.STATE_LAYOUT + (
    (keys.BASE_POS, 3),
    (keys.FOOT_POS, 12),
    (keys.Q_CMD, NUM_JOINTS),
    (keys.REWARD_TERMS, 6),
    (keys.REWARD, 1),
)
_FLAGS = (keys.UNSTABLE, keys.TERMINATED, keys.TRUNCATED, keys.DONE)


class QuadrupedEnv(EnvBase):
    """``num_envs`` quadrupeds, each in its own PyBullet world; batch size ``[num_envs]``."""

    def __init__(self, robot: RobotSpec, config: EnvConfig = EnvConfig(), *, num_envs: int = 1,
                 seed: int = 0):
        super().__init__(device="cpu", batch_size=torch.Size([num_envs]))
        self.robot, self.config, self.num_envs = robot, config, num_envs
        self.sims = [make_sim(robot, config.sim, seed=seed + i) for i in range(num_envs)]
        self._onset_rngs = [onset_rng(seed + i) for i in range(num_envs)]
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._last: list[dict] = [{} for _ in range(num_envs)]
        self._make_specs()

    @property
    def faults(self) -> list[Fault]:
        """The fault each robot's simulator applies now."""
        return [sim.fault for sim in self.sims]

    def _make_specs(self) -> None:
        n = (self.num_envs,)
        obs = {k: Unbounded(shape=n + (d,), dtype=torch.float32)
               for k, d in _FLOAT_ENTRIES if k != keys.REWARD}
        obs[keys.OBSERVATION] = Unbounded(shape=n + (keys.STATE_DIM,), dtype=torch.float32)
        obs[keys.UNSTABLE] = Categorical(2, shape=n + (1,), dtype=torch.bool)
        self.observation_spec = Composite(obs, shape=n)
        self.action_spec = Bounded(
            low=torch.as_tensor(self.robot.joint_lower, dtype=torch.float32).expand(n + (12,)),
            high=torch.as_tensor(self.robot.joint_upper, dtype=torch.float32).expand(n + (12,)),
            shape=n + (NUM_JOINTS,), dtype=torch.float32)
        self.reward_spec = Unbounded(shape=n + (1,), dtype=torch.float32)
        flag = Categorical(2, shape=n + (1,), dtype=torch.bool)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(),
                                   shape=n)

    def _pack(self) -> TensorDict:
        # One float32 buffer and one bool buffer, viewed per key: far cheaper than a
        # tensor per entry and robot.
        states = self._last
        flat = torch.from_numpy(np.stack([
            np.concatenate([np.asarray(s[k], dtype=np.float32).reshape(-1) for k, _ in _FLOAT_ENTRIES])
            for s in states]))
        flags = torch.from_numpy(np.array([[s[k] for k in _FLAGS] for s in states], dtype=bool))
        out, i = {}, 0
        for k, d in _FLOAT_ENTRIES:
            out[k] = flat[:, i:i + d]
            i += d
        out[keys.OBSERVATION] = flat[:, : keys.STATE_DIM]
        for j, k in enumerate(_FLAGS):
            out[k] = flags[:, j:j + 1]
        return TensorDict(out, batch_size=self.batch_size)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = reset_mask(tensordict, self.num_envs)
        has_fault = tensordict is not None and keys.FAULT_KIND in tensordict.keys()
        for i in np.flatnonzero(mask):
            sim = self.sims[i]
            fault = (Fault.from_arrays(tensordict[keys.FAULT_KIND][i].tolist(),
                                       tensordict[keys.FAULT_VALUE][i].tolist()) if has_fault else sim.fault)
            state = sim.reset(fault, target_vel=self.config.target_vel,
                              onset=self.config.episode_onset(self._onset_rngs[i]),
                              onset_lock=self.config.onset_lock)
            state.update(dict.fromkeys((keys.UNSTABLE, keys.TERMINATED, keys.TRUNCATED, keys.DONE), False))
            self._last[i] = state
            self._steps[i] = 0
        out = self._pack()
        out.exclude(keys.REWARD, inplace=True)
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions = tensordict[keys.ACTION].numpy()
        self._steps += 1
        for i, sim in enumerate(self.sims):
            state = sim.step(actions[i])
            terminated = bool(state["fell"])
            truncated = bool(self._steps[i] >= self.config.max_steps)
            state.update({keys.TERMINATED: terminated, keys.TRUNCATED: truncated,
                          keys.DONE: terminated or truncated})
            self._last[i] = state
        return self._pack()

    def _set_seed(self, seed: int | None) -> None:
        for i, sim in enumerate(self.sims):
            sim.rng = np.random.default_rng(None if seed is None else seed + i)
            self._onset_rngs[i] = onset_rng(None if seed is None else seed + i)

    def close(self, *, raise_if_closed: bool = True) -> None:
        for sim in self.sims:
            sim.close()
        super().close(raise_if_closed=raise_if_closed)
