"""Collection for Algorithm 1: the z source, the TorchRL collector, routing a round to B_i and C_i."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import Collector

from pipeline.learn.buffers import TaskBuffers
from pipeline.world import keys


class ZSource(TensorDictModuleBase):
    """Writes each robot's current task latent into the tensordict (the policy's first stage)."""

    in_keys: list = []
    out_keys = [keys.Z]

    def __init__(self, num_envs: int, latent_dim: int):
        super().__init__()
        self.register_buffer("z", torch.zeros(num_envs, latent_dim))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict.set(keys.Z, self.z.clone())


def make_collector(env, policy, num_envs: int, steps: int) -> Collector:
    """A TorchRL collector yielding [num_envs, steps] batches; envs reset themselves when done."""
    return Collector(env, policy, frames_per_batch=num_envs * steps, total_frames=-1,
                     split_trajs=False, auto_register_policy_transforms=False)


def store_round(data: TensorDictBase, buffers: TaskBuffers, *, to_context: bool = True) -> None:
    """Split a [robots, steps] batch by task (robot i runs task i) into B_i (and C_i)."""
    for robot in range(data.shape[0]):
        buffers.extend(robot, data[robot], to_context=to_context)


def round_stats(data: TensorDictBase, task_names: list[str]) -> dict[str, float]:
    """Per-task means of r1 (MELV per step) and of the reward over one collection batch."""
    terms = data[keys.NEXT, keys.REWARD_TERMS]
    reward = data[keys.NEXT, keys.REWARD]
    out = {}
    for i, name in enumerate(task_names):
        out[f"task/{name}/MELV"] = float(terms[i, :, 0].mean())
        out[f"task/{name}/reward_per_step"] = float(reward[i].mean())
    out["train/reward_per_step"] = float(reward.mean())
    out["train/falls"] = float(data[keys.NEXT, keys.TERMINATED].sum())
    return out
