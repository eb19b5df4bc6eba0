"""Per-task replay buffers B_i and context buffers C_i (Algorithm 1), on TorchRL storages."""

from __future__ import annotations

import warnings

import torch
from tensordict import TensorDictBase
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.data.replay_buffers.samplers import RandomSampler

from pipeline.world import keys

# What a transition keeps: the critic's clean state, the actor's noisy one, the action
# and what followed. Everything else the env publishes is dropped before storage.
STORED_KEYS = (
    keys.OBSERVATION, keys.OBSERVATION_ACTOR, keys.ACTION, keys.CONTEXT,
    (keys.NEXT, keys.OBSERVATION), (keys.NEXT, keys.OBSERVATION_ACTOR), (keys.NEXT, keys.REWARD),
    (keys.NEXT, keys.DONE), (keys.NEXT, keys.TERMINATED),
)
PRIVILEGED_KEYS = (keys.FAULT_VECTOR, (keys.NEXT, keys.FAULT_VECTOR))
"""Kept too where the env writes them (an oracle's run): the true fault, for its critic and actor."""


def context_vector(td: TensorDictBase) -> torch.Tensor:
    """(s, a, r, s') on the actor's (noisy) observations: at deployment the encoder sees no other."""
    return torch.cat([td[k] for k in keys.CONTEXT_PARTS], -1)


def transition_dim(obs_dim: int = keys.STATE_DIM, action_dim: int = 12) -> int:
    return 2 * obs_dim + action_dim + 1


def _buffer(capacity: int, batch_size: int) -> ReplayBuffer:
    return ReplayBuffer(storage=LazyTensorStorage(capacity), sampler=RandomSampler(),
                        batch_size=batch_size)


class TaskBuffers:
    """One replay buffer and one context buffer per task, kept apart."""

    def __init__(self, num_tasks: int, *, capacity: int, context_capacity: int, batch_size: int,
                 context_batch_size: int):
        self.replay = [_buffer(capacity, batch_size) for _ in range(num_tasks)]
        self.context = [_buffer(context_capacity, context_batch_size) for _ in range(num_tasks)]

    def __len__(self) -> int:
        return len(self.replay)

    def extend(self, task: int, data: TensorDictBase, *, to_context: bool = True) -> None:
        data = data.reshape(-1)
        data.set(keys.CONTEXT, context_vector(data))
        privileged = [k for k in PRIVILEGED_KEYS if k in data.keys(include_nested=True)]
        data = data.select(*STORED_KEYS, *privileged)
        self.replay[task].extend(data)
        if to_context:
            self.context[task].extend(data.select(keys.CONTEXT))

    def start_round(self, task: int) -> None:
        """Algorithm 1, line 4: task i's context buffer empties when its collection round starts."""
        self.context[task].empty()

    def ready(self, min_size: int) -> bool:
        return all(len(b) >= min_size for b in self.replay) and all(len(c) > 0 for c in self.context)

    def sample(self) -> tuple[TensorDictBase, torch.Tensor]:
        """A stacked RL batch [tasks, B] and a context batch [tasks, C, transition_dim]."""
        return torch.stack([b.sample() for b in self.replay]), self.sample_context()

    def sample_context(self) -> torch.Tensor:
        """A context batch per task [tasks, C, transition_dim], for z."""
        return torch.stack([c.sample()[keys.CONTEXT] for c in self.context])

    def transitions(self, per_task: int) -> torch.Tensor:
        """Up to ``per_task`` transitions of every task's replay buffer [N, transition_dim]."""
        with warnings.catch_warnings():  # another size than the constructor's is the point here
            warnings.filterwarnings("ignore", message="Got conflicting batch_sizes")
            return torch.cat([b.sample(min(per_task, len(b)))[keys.CONTEXT] for b in self.replay if len(b)])

    def state_dict(self) -> dict:
        """Only the filled part of each storage and its writer's state. ``ReplayBuffer.state_dict``
        would do the job but holds the whole preallocated capacity (4 GB for four 1e6 buffers),
        so the storage part stays hand-written; the writer's cursor goes through its own
        public ``state_dict``."""
        return {"replay": [_filled(b) for b in self.replay], "context": [_filled(c) for c in self.context]}

    def load_state_dict(self, state: dict) -> None:
        for buffers, saved in ((self.replay, state["replay"]), (self.context, state["context"])):
            for b, s in zip(buffers, saved):
                b.empty()
                if s["data"] is not None:
                    b.extend(s["data"])
                # Checkpoints from before the writer state was saved carry only the cursor.
                b.writer.load_state_dict(s["writer"] if "writer" in s else {"_cursor": s["cursor"]})


def _filled(buffer: ReplayBuffer) -> dict:
    n = len(buffer)
    data = buffer.storage[:n].clone() if n else None
    return {"data": data, "writer": buffer.writer.state_dict()}
