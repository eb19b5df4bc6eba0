"""Build the standard transformed env: sim + FaultInjection + ObservationNoise + RAGResidual.

Recipes may build their own stack instead; this is the default bill of materials.
"""

from __future__ import annotations

from collections.abc import Sequence

from torchrl.envs import Compose, TransformedEnv

from pipeline.env import EnvConfig, QuadrupedEnv
from pipeline.faults import Fault
from pipeline.gait import GaitParams, ReferenceGait
from pipeline.robots import RobotSpec
from transforms import FaultInjection, ObservationNoise, RAGResidual


def make_gait(robot: RobotSpec, config: EnvConfig, params: GaitParams | None = None,
              ref_leg: str = "FL") -> ReferenceGait:
    return ReferenceGait(robot, params, control_dt=config.sim.control_dt, speed=config.speed,
                         heading=config.heading, ref_leg=ref_leg)


def make_env(robot: RobotSpec, config: EnvConfig = EnvConfig(), *, fault: Fault | None = None,
             tasks: Sequence[str | Sequence[str]] = (), level: int = 0, noise: bool = True,
             residual_bound: float = 0.3, ref_leg: str = "FL", gait_params: GaitParams | None = None,
             num_envs: int = 1, seed: int = 0) -> TransformedEnv:
    """The env a policy sees: its action is a residual over the RAG; its state has a noisy copy."""
    base = QuadrupedEnv(robot, config, num_envs=num_envs, seed=seed)
    if fault is None and not tasks:
        fault = Fault()  # healthy robot
    transforms = [FaultInjection(tasks=tasks, fault=fault, level=level, seed=seed)]
    if noise:
        transforms.append(ObservationNoise(seed=seed))
    transforms.append(RAGResidual(gait=make_gait(robot, config, gait_params, ref_leg),
                                  bound=residual_bound))
    return TransformedEnv(base, Compose(*transforms))
