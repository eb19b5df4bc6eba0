"""Pieces of the meta-SAC loop kept out of the recipe: z source, collection, logging, checkpoints."""

from __future__ import annotations

import csv
import os
import pickle
import random
import time
from collections import defaultdict

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import Collector

from pipeline import keys
from pipeline.buffers import TaskBuffers
from pipeline.cli import CliError

CHECKPOINT_FORMAT = "motorstuck/meta-sac/1"
Z = "z"


class ZSource(TensorDictModuleBase):
    """Writes each robot's current task latent into the tensordict (the policy's first stage)."""

    in_keys: list = []
    out_keys = [Z]

    def __init__(self, num_envs: int, latent_dim: int):
        super().__init__()
        self.register_buffer("z", torch.zeros(num_envs, latent_dim))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict.set(Z, self.z.clone())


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
    terms = data["next", keys.REWARD_TERMS]
    reward = data["next", keys.REWARD]
    out = {}
    for i, name in enumerate(task_names):
        out[f"task/{name}/MELV"] = float(terms[i, :, 0].mean())
        out[f"task/{name}/reward_per_step"] = float(reward[i].mean())
    out["train/reward_per_step"] = float(reward.mean())
    out["train/falls"] = float(data["next", "terminated"].sum())
    return out


class MetricLog:
    """Fixed metric names to wandb / CSV (via TorchRL loggers) and an in-memory history."""

    def __init__(self, kind: str, run_dir: str, run_name: str, config: dict, project: str = "motorstuck"):
        self.history: dict[str, list[tuple[int, float]]] = defaultdict(list)
        self.logger = None
        if kind == "wandb":
            from torchrl.record.loggers import WandbLogger

            offline = not os.environ.get("WANDB_API_KEY")
            if offline:
                os.environ.setdefault("WANDB_MODE", "offline")
            self.logger = WandbLogger(exp_name=run_name, offline=offline, save_dir=run_dir,
                                      project=project, config=config, log_env_packages=False)
        elif kind == "csv":
            from torchrl.record.loggers import CSVLogger

            self.logger = CSVLogger(exp_name=run_name, log_dir=run_dir)
            self.logger.log_hparams({k: str(v) for k, v in config.items()})
        self.run_dir = run_dir

    def log(self, metrics: dict[str, float], step: int) -> None:
        for name, value in metrics.items():
            self.history[name].append((step, float(value)))
            if self.logger is not None:
                self.logger.log_scalar(name, float(value), step=step)

    def write_csv(self, path: str) -> None:
        names = sorted(self.history)
        rows: dict[int, dict[str, float]] = defaultdict(dict)
        for name in names:
            for step, value in self.history[name]:
                rows[step][name] = value
        tmp = path + ".tmp"
        with open(tmp, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["frames", *names])
            for step in sorted(rows):
                writer.writerow([step, *(rows[step].get(n, "") for n in names)])
        os.replace(tmp, path)

    def close(self) -> None:
        if self.logger is not None and hasattr(self.logger, "experiment"):
            finish = getattr(self.logger.experiment, "finish", None)
            if finish is not None:
                finish()


class Timer:
    def __init__(self):
        self.totals: dict[str, float] = defaultdict(float)

    def __call__(self, name: str):
        timer = self

        class _Span:
            def __enter__(self):
                self.start = time.perf_counter()

            def __exit__(self, *exc):
                timer.totals[name] += time.perf_counter() - self.start

        return _Span()


def rng_state() -> dict:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def set_rng_state(state: dict) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])


def snapshot(parts: dict, counters: dict, *, faults, log: MetricLog, timer: Timer, **extra) -> dict:
    """A checkpoint's payload: each part's ``state_dict`` (agent, loss, optimizer, buffers),
    the counters, the curriculum and its RNG, the global RNGs, the metric history and the
    time spent so far."""
    return {**{k: part.state_dict() for k, part in parts.items()}, **counters, **extra,
            "fault_rng": faults.rng.bit_generator.state, "level": faults.level, "rng": rng_state(),
            "history": dict(log.history), "timer": dict(timer.totals)}


def restore(state: dict, parts: dict, *, faults, log: MetricLog, timer: Timer) -> tuple[int, int, int]:
    """Load a ``snapshot`` into the parts; returns (frames, rounds, updates). Checkpoints
    written before the timer was saved restart the time totals from zero."""
    for k, part in parts.items():
        part.load_state_dict(state[k])
    faults.rng.bit_generator.state = state["fault_rng"]
    set_rng_state(state["rng"])
    log.history.update({k: list(v) for k, v in state["history"].items()})
    timer.totals.update(state.get("timer", {}))
    return state["frames"], state["rounds"], state["updates"]


def save_checkpoint(path: str, payload: dict) -> None:
    """Atomic: a run killed while saving leaves the previous checkpoint intact."""
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    tmp = path + ".tmp"
    torch.save({"format": CHECKPOINT_FORMAT, **payload}, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: str) -> dict:
    """Load a checkpoint, or raise ``CliError`` with one clear line when it is unusable."""
    if not os.path.isfile(path):
        raise CliError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except (EOFError, RuntimeError, pickle.UnpicklingError, ValueError, OSError, AttributeError,
            ImportError, IndexError, KeyError):
        raise CliError(f"checkpoint {path} is truncated or not a torch checkpoint") from None
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise CliError(f"checkpoint {path} is not a meta-SAC checkpoint of this project "
                       f"(format {found!r}, expected {CHECKPOINT_FORMAT!r})")
    return payload
