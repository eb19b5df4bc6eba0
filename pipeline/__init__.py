"""Simulator, gait math, env, CLIs and helpers of the motor-stuck locomotion library."""

import gymnasium as _gym

ENV_ID = "MotorStuckQuadruped-v0"
"""The gymnasium id; registered by name so that importing ``pipeline`` pulls in no torch."""

if ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="pipeline.envs.gym_env:MotorStuckQuadrupedEnv")
