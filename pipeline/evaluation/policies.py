"""Every recipe's checkpoint as one thing that acts: ``load_policy(path)``.

Three checkpoint families exist, told apart by the format each checkpoint records: the
meta-SAC family (every model-free recipe: Ref+MetaRL, the SAC and REDQ baselines, the
ablations), the Decision Transformer and the model-based (MPC) methods. ``pipeline.evaluate``,
``pipeline.rollout --policy`` and ``pipeline.export`` read a checkpoint through this module, so
a new family is one loader here and those commands know it. (Table V,
``evaluation/inference.py``, still builds each family's bare step itself.)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from pipeline.learn.checkpoint import CHECKPOINT_FORMAT, CheckpointError, load_checkpoint
from pipeline.learn.runspec import RunSpec, agent_from_payload
from pipeline.world.env_config import EnvConfig
from pipeline.world.robots import RobotSpec, make_robot

META_SAC, DT, MPC = "meta-SAC", "Decision Transformer", "model-based (MPC)"


@dataclass
class Policy:
    """A trained policy as its method runs it at evaluation."""

    family: str
    """META_SAC, DT or MPC."""
    spec: RunSpec
    """The run's saved config."""
    robot: RobotSpec
    make: Callable[[list, EnvConfig], object] = field(repr=False)
    """``make(true_legs, env_config)``: a fresh ``run_episodes`` controller for a batch of robots."""
    agent: object | None = field(default=None, repr=False)
    """The meta-SAC family's ``Agent`` (export, diagnostics); None for the others."""
    not_exportable: str | None = None
    """Why ``pipeline.export`` refuses this family (None: it exports)."""

    @property
    def method(self) -> str:
        return self.spec.method

    @property
    def residual(self) -> str:
        return self.spec.residual

    @property
    def residual_bound(self) -> float:
        return self.spec.residual_bound

    def controller(self, true_legs: list, env_config: EnvConfig):
        return self.make(true_legs, env_config)


def _meta_sac(payload: dict, urdf: str | None) -> Policy:
    from pipeline.learn.adaptation import Adaptive

    agent, robot, spec = agent_from_payload(payload, urdf)
    method = spec.method_kwargs()

    def make(true_legs, env_config):
        return Adaptive(agent, adapt_steps=spec.adapt_steps, true_legs=true_legs,
                        use_context=method["use_context"])
    return Policy(META_SAC, spec, robot, make, agent=agent)


def _dt(payload: dict, urdf: str | None) -> Policy:
    from pipeline.learn.dt_controller import DTController, dt_from_payload

    policy, config, target = dt_from_payload(payload)
    spec = RunSpec(config)

    def make(true_legs, env_config):
        return DTController(policy, target_return=target, context=config["context"])
    return Policy(DT, spec, make_robot(config["robot"], urdf or config.get("urdf")), make,
                  not_exportable="the deploy loop runs the actor, encoder and recognizer graphs; it "
                                 "keeps no context of past steps and returns-to-go, which the DT reads")


def _mpc(payload: dict, urdf: str | None) -> Policy:
    from pipeline.learn.mbrl.runs import make_controller, mpc_from_payload

    learner, config = mpc_from_payload(payload)
    spec = RunSpec(config)

    def make(true_legs, env_config):
        return make_controller(config, learner, env_config.target_vel)
    return Policy(MPC, spec, make_robot(config["robot"], urdf or config.get("urdf")), make,
                  not_exportable="an MPC policy plans online with its dynamics model (CEM or random "
                                 "shooting over sampled action sequences); the deploy loop runs one "
                                 "feed-forward actor graph")


def _families() -> dict[str, Callable[[dict, str | None], Policy]]:
    from pipeline.learn.dt_controller import DT_FORMAT
    from pipeline.learn.mbrl.runs import MBRL_FORMAT

    return {CHECKPOINT_FORMAT: _meta_sac, DT_FORMAT: _dt, MBRL_FORMAT: _mpc}


def load_policy(path: str, urdf: str | None = None) -> Policy:
    """The policy of any recipe's checkpoint; ``CheckpointError`` (one line) on a bad file."""
    families = _families()
    payload = load_checkpoint(path, expected=tuple(families))
    return families[payload["format"]](payload, urdf)


def require_exportable(policy: Policy, path: str) -> None:
    if policy.not_exportable:
        raise CheckpointError(f"checkpoint {path} is a {policy.family} checkpoint ({policy.method}); "
                              f"it cannot be exported: {policy.not_exportable}")
