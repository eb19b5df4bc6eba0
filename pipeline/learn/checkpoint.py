"""Checkpoints: what a run saves to resume exactly (parts, counters, curriculum, RNGs, history, time)."""

from __future__ import annotations

import os
import pickle
import random

import numpy as np
import torch

from pipeline.learn.run_log import MetricLog, RunClock
from pipeline.world.errors import BadInput

CHECKPOINT_FORMAT = "motorstuck/meta-sac/1"


class CheckpointError(BadInput):
    """A checkpoint file is missing, truncated or not one of this project's."""


def rng_state() -> dict:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def set_rng_state(state: dict) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])


def snapshot(parts: dict, counters: dict, *, faults, log: MetricLog, timer: RunClock, **extra) -> dict:
    """A checkpoint's payload: each part's ``state_dict`` (agent, buffers; an algorithm's
    ``STATE_KEYS`` entries, loss and optimizer, each at the top level as before the interface),
    the counters, the curriculum and its RNG, the global RNGs, the metric history and the
    time spent so far."""
    states = {}
    for k, part in parts.items():  # an algorithm's entries (loss, optimizer) sit at the top level
        states.update(part.state_dict() if hasattr(part, "STATE_KEYS") else {k: part.state_dict()})
    return {**states, **counters, **extra,
            "fault_rng": faults.rng.bit_generator.state, "level": faults.level, "rng": rng_state(),
            "history": dict(log.history), "timer": dict(timer.totals)}


SHAPING_FIELDS = ("loss", "critic", "num_critics", "critic_subset", "use_context", "latent_dim")
"""Config fields that shape what a checkpoint holds: a resume must keep them (a default that
changed since the run started, such as ``critic``'s, would otherwise fail deep in a state dict)."""


def check_resume_config(state: dict, config: dict, path: str) -> None:
    """``CheckpointError`` (one line, naming the flag) when the run to resume differs from the
    checkpoint's config in a ``SHAPING_FIELDS`` field; checkpoints without a config pass."""
    saved = state.get("config")
    if not isinstance(saved, dict):
        return
    for field in SHAPING_FIELDS:
        if field in saved and field in config and saved[field] != config[field]:
            name = field.replace("_", "-")
            value = saved[field]
            flag = (f"--{'' if value else 'no-'}{name}" if isinstance(value, bool) else f"--{name} {value}")
            raise CheckpointError(f"checkpoint {path} trained with {field} {value!r}, this run asks "
                                  f"for {config[field]!r}; resume with {flag}")


def restore(state: dict, parts: dict, *, faults, log: MetricLog, timer: RunClock) -> tuple[int, int, int]:
    """Load a ``snapshot`` into the parts; returns (frames, rounds, updates). Checkpoints
    written before the timer was saved restart the time totals from zero."""
    for k, part in parts.items():
        keys = getattr(part, "STATE_KEYS", None)
        part.load_state_dict({key: state[key] for key in keys} if keys else state[k])
    faults.rng.bit_generator.state = state["fault_rng"]
    set_rng_state(state["rng"])
    log.history.update({k: list(v) for k, v in state["history"].items()})
    timer.restored.update(state.get("timer", {}))
    return state["frames"], state["rounds"], state["updates"]


def save_checkpoint(path: str, payload: dict, *, format: str = CHECKPOINT_FORMAT) -> None:
    """Atomic: a run killed while saving leaves the previous checkpoint intact."""
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    tmp = path + ".tmp"
    torch.save({"format": format, **payload}, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: str, expected: str | tuple[str, ...] = CHECKPOINT_FORMAT) -> dict:
    """Load a checkpoint of format ``expected`` (or of any of several), or raise
    ``CheckpointError`` with one clear line when it is unusable."""
    if not os.path.isfile(path):
        raise CheckpointError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except (EOFError, RuntimeError, pickle.UnpicklingError, ValueError, OSError, AttributeError,
            ImportError, IndexError, KeyError):
        raise CheckpointError(f"checkpoint {path} is truncated or not a torch checkpoint") from None
    allowed = (expected,) if isinstance(expected, str) else tuple(expected)
    if not isinstance(payload, dict) or payload.get("format") not in allowed:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        if len(allowed) > 1:
            raise CheckpointError(f"checkpoint {path} is not a checkpoint of this project (format "
                                  f"{found!r}; valid: {', '.join(repr(a) for a in allowed)})")
        what = "meta-SAC" if expected == CHECKPOINT_FORMAT else expected.split("/")[1]
        raise CheckpointError(f"checkpoint {path} is not a {what} checkpoint of this project "
                              f"(format {found!r}, expected {expected!r})")
    return payload
