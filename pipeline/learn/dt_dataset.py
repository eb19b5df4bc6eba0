"""The Decision Transformer's offline dataset: episodes of per-task experts at the
curriculum's angles (``pipeline.evaluation.expert_episodes``), with observation, action,
reward and return-to-go per step.

Kept in a TorchRL ``TensorDictReplayBuffer`` over a ``LazyTensorStorage``, sampled as
contexts of K consecutive steps of one episode (``SliceSampler``), and written to disk with
the buffer's own ``dumps`` (memory-mapped tensors, no pickle of the data) beside a JSON
manifest.
"""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, SliceSampler, TensorDictReplayBuffer

from pipeline.world import keys
from pipeline.world.errors import BadInput

MANIFEST = "manifest.json"
BUFFER = "buffer"


def returns_to_go(rewards: np.ndarray) -> np.ndarray:
    """R_t = sum of rewards from step t to the episode's end (undiscounted, as in the DT paper)."""
    return np.cumsum(np.asarray(rewards, dtype=np.float64)[::-1])[::-1].copy()


def make_buffer(capacity: int, *, context: int, batch_size: int) -> TensorDictReplayBuffer:
    """Samples ``batch_size`` contexts of ``context`` consecutive steps of one episode each
    (episodes shorter than the context are never sampled), flat as [batch_size * context]."""
    sampler = SliceSampler(slice_len=context, traj_key=keys.EPISODE, strict_length=True)
    return TensorDictReplayBuffer(storage=LazyTensorStorage(capacity), sampler=sampler,
                                  batch_size=batch_size * context)


def build_dataset(episodes: list[TensorDict], *, context: int, batch_size: int) -> TensorDictReplayBuffer:
    """One buffer of all ``episodes``, each given its index under ``keys.EPISODE``."""
    for i, episode in enumerate(episodes):
        episode.set(keys.EPISODE, torch.full((episode.shape[0],), i, dtype=torch.int64))
    data = torch.cat(episodes)
    buffer = make_buffer(data.shape[0], context=context, batch_size=batch_size)
    buffer.extend(data)
    return buffer


def save_dataset(buffer: TensorDictReplayBuffer, directory: str, manifest: dict) -> None:
    """The buffer (its own ``dumps``) and ``manifest.json``, written to a temporary folder
    first and moved into place, so a killed save leaves no half-written dataset."""
    tmp = directory.rstrip("/") + ".tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    buffer.dumps(os.path.join(tmp, BUFFER))
    with open(os.path.join(tmp, MANIFEST), "w") as f:
        json.dump(manifest, f, indent=2)
    shutil.rmtree(directory, ignore_errors=True)
    os.replace(tmp, directory)


def load_dataset(directory: str, *, context: int, batch_size: int) -> tuple[TensorDictReplayBuffer, dict]:
    path = os.path.join(directory, MANIFEST)
    if not os.path.isfile(path):
        raise BadInput(f"no DT dataset in {directory} (no {MANIFEST}); valid: a folder written by "
                       "recipes/decision_transformer.py")
    with open(path) as f:
        manifest = json.load(f)
    buffer = make_buffer(int(manifest["frames"]), context=context, batch_size=batch_size)
    buffer.loads(os.path.join(directory, BUFFER))
    return buffer, manifest


def sample_contexts(buffer: TensorDictReplayBuffer, batch_size: int, context: int) -> TensorDict:
    """A batch of contexts, [batch_size, context]."""
    return buffer.sample().reshape(batch_size, context)
