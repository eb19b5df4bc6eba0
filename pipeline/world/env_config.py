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
    onset_range: tuple[float, float] | None = None
    """Random onset: each episode's onset drawn uniformly in [low, high) s (``onset_rng``'s
    stream, one per robot and seed, so every method meets the same onsets); overrides
    ``onset_seconds``. None: ``onset_seconds``."""

    onset_fraction: float = 1.0
    """With ``onset_range``: the share of episodes with a drawn onset; the others have their
    fault from the start (training on both)."""

    def episode_onset(self, rng: np.random.Generator) -> float | None:
        """The onset of the next episode: drawn from ``rng`` with ``onset_range`` (in a share
        ``onset_fraction`` of the episodes; None in the others), else ``onset_seconds``."""
        if self.onset_range is None:
            return self.onset_seconds
        low, high = self.onset_range
        onset = float(rng.uniform(low, high))
        if self.onset_fraction < 1.0 and rng.random() >= self.onset_fraction:
            return None
        return onset

    @property
    def max_steps(self) -> int:
        return int(round(self.episode_seconds / self.sim.control_dt))

    @property
    def target_vel(self) -> np.ndarray:
        return self.speed * np.array([np.cos(self.heading), np.sin(self.heading)])


ONSET_STREAM = 7_331
"""Seeds ``onset_rng`` apart from the sim's and the noise's streams."""


def onset_rng(seed: int | None) -> np.random.Generator:
    """The random-onset stream of the robot whose sim is seeded ``seed`` (the deploy loop's and
    the env's robot i, seeded ``seed + i``, draw alike)."""
    return np.random.default_rng(None if seed is None else [ONSET_STREAM, seed])


def make_gait(robot: RobotSpec, config: EnvConfig, params: GaitParams | None = None,
              ref_leg: str = "FL") -> ReferenceGait:
    return ReferenceGait(robot, params, control_dt=config.sim.control_dt, speed=config.speed,
                         heading=config.heading, ref_leg=ref_leg)
