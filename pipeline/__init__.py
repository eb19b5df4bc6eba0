"""The motor-stuck locomotion library. The modules here are the public commands (``python -m
pipeline.rollout``, ``.evaluate``, ``.compare``, ``.export``, ``.deploy``, ``.bench``); the layers
below are the subpackages, one per folder (see the README, "Where things live")."""

import gymnasium as _gym

ENV_ID = "MotorStuckQuadruped-v0"
"""The gymnasium id; registered by name so that importing ``pipeline`` pulls in no torch."""

if ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="pipeline.envs.gym_env:MotorStuckQuadrupedEnv")
