"""The motor-stuck locomotion library. The modules here are the public commands (``python -m
pipeline.rollout``, ``.evaluate``, ``.compare``, ``.export``, ``.deploy``, ``.bench``); the layers
below are the subpackages, one per folder (see docs/architecture.md)."""

import os as _os

import gymnasium as _gym

# torchrl logs an INFO line per replay-buffer storage it builds (a dozen per run, in every
# worker process too, which inherit the variable); a user sets RL_LOGGING_LEVEL=INFO to see them.
_os.environ.setdefault("RL_LOGGING_LEVEL", "WARNING")

ENV_ID = "MotorStuckQuadruped-v0"
"""The gymnasium id; registered by name so that importing ``pipeline`` pulls in no torch."""

if ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="pipeline.envs.gym_env:MotorStuckQuadrupedEnv")
