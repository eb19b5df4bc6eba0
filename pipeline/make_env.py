"""Build the standard transformed env: sim + FaultInjection + ObservationNoise + RAGResidual.

Recipes may build their own stack instead; this is the default bill of materials.
"""

from __future__ import annotations

from collections.abc import Sequence

from torchrl.envs import Compose, TransformedEnv

from pipeline.env import EnvConfig, QuadrupedEnv
from pipeline.env_config import make_gait
from pipeline.faults import Fault
from pipeline.gait import GaitParams
from pipeline.robots import RobotSpec
from transforms import FaultInjection, FootholdResidual, ObservationNoise, RAGResidual, StandingResidual

RESIDUALS = ("joint", "foothold", "standing")
"""What the policy's action means: a joint residual over the RAG (the method), a foot-target
residual over the RAG (Foothold ablation) or a joint residual over the standing pose (NoRef)."""


def make_env(robot: RobotSpec, config: EnvConfig = EnvConfig(), *,
             fault: Fault | Sequence[Fault] | None = None, tasks: Sequence[str | Sequence[str]] = (),
             level: int = 0, per_env: bool = False, noise: bool = True,
             residual: str = "joint", residual_bound: float = 0.3, ref_leg: str | Sequence[str] = "FL",
             gait_params: GaitParams | None = None, num_envs: int = 1, seed: int = 0) -> TransformedEnv:
    """The env a policy sees: its action is a residual over the RAG; its state has a noisy copy.

    ``fault`` is one fault for every robot or a sequence with one per robot; ``ref_leg``
    is one leg or a sequence with one per robot.
    """
    base = QuadrupedEnv(robot, config, num_envs=num_envs, seed=seed)
    if fault is None and not tasks:
        fault = Fault()  # healthy robot
    transforms = [FaultInjection(tasks=tasks, fault=fault, level=level, per_env=per_env, seed=seed)]
    if noise:
        transforms.append(ObservationNoise(seed=seed))
    legs = [ref_leg] * num_envs if isinstance(ref_leg, str) else list(ref_leg)
    rag = make_residual(residual, robot, config, bound=residual_bound, gait_params=gait_params,
                        ref_leg=legs[0])
    transforms.append(rag)
    env = TransformedEnv(base, Compose(*transforms))
    if hasattr(rag, "set_reference_leg"):
        set_reference_legs(rag, legs)
    return env


def set_reference_legs(residual, legs: Sequence[str]) -> None:
    """Robot i's RAG reference leg becomes ``legs[i]``: a phase-continuous switch, and a
    no-op for a robot already on that leg."""
    for i, leg in enumerate(legs):
        residual.set_reference_leg(leg, index=i)


def make_residual(kind: str, robot: RobotSpec, config: EnvConfig, *, bound: float,
                  gait_params: GaitParams | None = None, ref_leg: str = "FL"):
    """The last transform of the stack, by name (one of ``RESIDUALS``)."""
    if kind == "joint":
        return RAGResidual(gait=make_gait(robot, config, gait_params, ref_leg), bound=bound)
    if kind == "foothold":
        return FootholdResidual(gait=make_gait(robot, config, gait_params, ref_leg), bound=bound)
    if kind == "standing":
        return StandingResidual(robot=robot, bound=bound)
    raise ValueError(f"unknown residual {kind!r}; valid choices: {', '.join(RESIDUALS)}")
