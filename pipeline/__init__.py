"""Simulator, gait math, env, CLIs and helpers of the motor-stuck locomotion library."""

import gymnasium as _gym

from pipeline.gym_env import ENV_ID as _ENV_ID

if _ENV_ID not in _gym.registry:
    _gym.register(id=_ENV_ID, entry_point="pipeline.gym_env:MotorStuckQuadrupedEnv")
