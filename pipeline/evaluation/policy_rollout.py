"""One episode of a trained checkpoint (Ref+MetaRL and its variants, with Algorithm 2's
adaptation where the method has it), as ``python -m pipeline.rollout --policy FILE`` runs it."""

from __future__ import annotations

import dataclasses

from pipeline.evaluation.episodes import run_episode
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.runspec import agent_from_checkpoint
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import Fault
from pipeline.world.robots import RobotSpec


def run_checkpoint(path: str, robot: RobotSpec, fault: Fault, config: EnvConfig, *, ref_leg: str = "FL",
                   seed: int = 0, urdf: str | None = None) -> tuple[dict, dict, str, EnvConfig]:
    """(rollout arrays, metrics, the method's label, the config it ran): the sim runs as the
    policy was trained (held or ramped commands)."""
    agent, _, spec = agent_from_checkpoint(path, urdf=urdf)
    method = spec.method_kwargs()
    controller = Adaptive(agent, adapt_steps=spec.adapt_steps, use_context=method["use_context"],
                          true_legs=[fault.injured_legs[0] if fault.joints else None])
    config = dataclasses.replace(config, sim=dataclasses.replace(config.sim, command_ramp=spec.command_ramp))
    data, metrics = run_episode(robot, fault, config, ref_leg=ref_leg, seed=seed, controller=controller,
                                residual=method["residual"], residual_bound=method["residual_bound"])
    metrics["checkpoint"] = path
    return data, metrics, method["method"], config
