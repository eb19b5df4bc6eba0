"""What a run asks of the simulated world; torch-free, so the deploy path can use it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.world.gait import GaitParams, ReferenceGait
from pipeline.world.robots import RobotSpec
from pipeline.world.sim import SimConfig


@dataclass(frozen=True)
class EnvConfig:
    """What a run asks of the simulated world."""

    sim: SimConfig = field(default_factory=SimConfig)
    episode_seconds: float = 10.0
    speed: float = 0.5
    """Target speed v_d (m/s)."""
    heading: float = 0.0
    """Target direction rho relative to the start heading (rad), eqs. (14)-(15)."""
    onset_seconds: float | None = None
    """When the fault strikes (s into the episode; ``QuadrupedSim.reset``'s ``onset``): the
    robot walks healthy until then, and a stuck joint locks where it is. None: from the start."""
    onset_lock: str = "current"
    """current (a stuck joint locks at its angle at onset) or stated (at the fault's angle)."""

    @property
    def max_steps(self) -> int:
        return int(round(self.episode_seconds / self.sim.control_dt))

    @property
    def target_vel(self) -> np.ndarray:
        return self.speed * np.array([np.cos(self.heading), np.sin(self.heading)])


def make_gait(robot: RobotSpec, config: EnvConfig, params: GaitParams | None = None,
              ref_leg: str = "FL") -> ReferenceGait:
    return ReferenceGait(robot, params, control_dt=config.sim.control_dt, speed=config.speed,
                         heading=config.heading, ref_leg=ref_leg)
