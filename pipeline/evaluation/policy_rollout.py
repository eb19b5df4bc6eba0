"""One episode of a trained checkpoint of any recipe (Algorithm 2's adaptation where the
method has it), as ``python -m pipeline.rollout --policy FILE`` runs it."""

from __future__ import annotations

import dataclasses

from pipeline.evaluation.episodes import run_episodes
from pipeline.evaluation.policies import load_policy
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.runspec import RunSpec
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import Fault
from pipeline.world.online_selection import OnlineSelectionConfig
from pipeline.world.robots import RobotSpec


def checkpoint_episodes(agent, spec: RunSpec, robot: RobotSpec, faults: list[Fault], config: EnvConfig, *,
                        true_legs: list[str | None] | None = None, seed: int = 0, ref_leg: str = "FL",
                        use_context: bool | None = None, wrap=None):
    """A trained policy's episodes as its method runs it (Algorithm 2 where the method has a
    context, its residual and bound): (``run_episodes``' results, the controller).
    ``use_context`` overrides the method's; ``wrap(controller)`` may wrap the controller
    (the DT dataset's ``Recorder``)."""
    method = spec.method_kwargs()
    controller = Adaptive(agent, adapt_steps=spec.adapt_steps, true_legs=true_legs,
                          use_context=method["use_context"] if use_context is None else use_context)
    controller = wrap(controller) if wrap is not None else controller
    out = run_episodes(robot, faults, config, ref_leg=ref_leg, seed=seed, controller=controller,
                       residual=method["residual"], residual_bound=method["residual_bound"])
    return out, controller


def run_checkpoint(path: str, robot: RobotSpec, fault: Fault, config: EnvConfig, *, ref_leg: str = "FL",
                   seed: int = 0, urdf: str | None = None,
                   online: OnlineSelectionConfig | None = None) -> tuple[dict, dict, str, EnvConfig]:
    """(rollout arrays, metrics, the method's label, the config it ran): the sim runs as the
    policy was trained (held or ramped commands). ``online``: the online selection module
    instead of Algorithm 2."""
    policy = load_policy(path, urdf=urdf)
    sim = dataclasses.replace(config.sim, command_ramp=policy.spec.command_ramp)
    config = dataclasses.replace(config, sim=sim)
    true_legs = [fault.injured_legs[0] if fault.joints else None]
    (data, metrics), = run_episodes(robot, [fault], config, ref_leg=ref_leg, seed=seed,
                                    controller=(policy.online_controller(true_legs, online) if online
                                                else policy.controller(true_legs, config)),
                                    residual=policy.residual,
                                    residual_bound=policy.residual_bound)
    metrics["checkpoint"] = path
    return data, metrics, policy.method, config
