"""The same simulator as a gymnasium env, for use outside TorchRL.

    import gymnasium as gym, pipeline
    env = gym.make("MotorStuckQuadruped-v0", robot="a1", stuck={"FL_knee": 1.8})
    env = gym.make("MotorStuckQuadruped-v0", faults=["FL_knee=free", "HR_hip=weak:0.3"])

Observation: a ``Dict`` of the named state parts of ``keys.STATE_LAYOUT`` plus the
RAG's ``q_ref``; action: the joint-position residual over the RAG, in
[-residual_bound, residual_bound] rad. ``info`` carries the six reward terms.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import gymnasium as gym
import numpy as np

from pipeline.world import keys
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND, compose_command
from pipeline.world.env_config import EnvConfig, make_gait
from pipeline.world.faults import make_fault, parse_faults, sample_angle
from pipeline.world.robots import make_robot
from pipeline.world.sim import SimConfig, make_sim


class MotorStuckQuadrupedEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, robot: str = "a1", urdf: str | None = None,
                 stuck: Mapping[str, float] | None = None, faults: Sequence[str] = (),
                 tasks: Sequence[str] = (), level: int = 0, speed: float = 0.5, heading: float = 0.0,
                 terrain: str = "flat", episode_seconds: float = 10.0,
                 residual_bound: float = DEFAULT_RESIDUAL_BOUND, ref_leg: str = "FL"):
        """``stuck``: ``{joint: angle}``; ``faults``: texts of any fault kind, e.g.
        ``["FL_knee=free", "HR_hip=weak:0.3"]`` (``pipeline.world.faults.parse_faults``)."""
        self.robot = make_robot(robot, urdf)
        self.config = EnvConfig(sim=SimConfig(terrain=terrain), episode_seconds=episode_seconds,
                                speed=speed, heading=heading)
        self.fixed = self._fault(stuck or {}, faults)
        self.tasks, self.level = tuple(tasks), level
        self.sim = make_sim(self.robot, self.config.sim)
        self.gait = make_gait(self.robot, self.config, ref_leg=ref_leg)
        self.bound = residual_bound
        box = lambda n: gym.spaces.Box(-np.inf, np.inf, (n,), np.float32)  # noqa: E731
        self.observation_space = gym.spaces.Dict(
            {k: box(n) for k, n in keys.STATE_LAYOUT} | {keys.Q_REF: box(12)})
        self.action_space = gym.spaces.Box(-residual_bound, residual_bound, (12,), np.float32)

    def _fault(self, stuck: Mapping[str, float], faults: Sequence[str]):
        """``{joint: angle}`` and fault texts as one validated fault (a joint named twice fails)."""
        return parse_faults([*(f"{j}={a}" for j, a in stuck.items()), *faults], self.robot)

    def _obs(self, state: dict) -> dict[str, np.ndarray]:
        obs = {k: np.asarray(state[k], dtype=np.float32) for k, _ in keys.STATE_LAYOUT}
        obs[keys.Q_REF] = self.gait.command().astype(np.float32)
        return obs

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        if "stuck" in options or "faults" in options:
            fault = self._fault(options.get("stuck", {}), options.get("faults", ()))
        elif self.tasks:
            joint = self.tasks[int(self.np_random.integers(len(self.tasks)))]
            fault = make_fault({joint: sample_angle(joint, self.level, self.np_random)}, self.robot)
        else:
            fault = self.fixed
        self.fault = fault
        state = self.sim.reset(fault, target_vel=self.config.target_vel)
        self.gait.reset()
        self.steps = 0
        return self._obs(state), {"stuck": fault.as_dict(), "fault": fault.specs()}

    def step(self, action):
        state = self.sim.step(compose_command(self.gait.command(), np.asarray(action, dtype=np.float64),
                                              self.bound))
        self.gait.update(state[keys.FOOT_CONTACT])
        self.steps += 1
        terminated = bool(state["fell"])
        truncated = self.steps >= self.config.max_steps
        info = {keys.REWARD_TERMS: state[keys.REWARD_TERMS], keys.UNSTABLE: state[keys.UNSTABLE],
                keys.BASE_POS: state[keys.BASE_POS]}
        return self._obs(state), float(state[keys.REWARD]), terminated, truncated, info

    def close(self):
        self.sim.close()
