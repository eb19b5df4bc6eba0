"""Every recipe's checkpoint as one thing that acts: ``load_policy(path)``.

Three checkpoint families exist, told apart by the format each checkpoint records: the
meta-SAC family (every model-free recipe: Ref+MetaRL, the SAC and REDQ baselines, the
ablations), the Decision Transformer and the model-based (MPC) methods. ``pipeline.evaluate``,
``pipeline.rollout --policy`` and ``pipeline.export`` read a checkpoint through this module, so
a new family is one ``Family`` here and those commands know it; Table V
(``evaluation/inference.py``) times each policy's ``timed_step``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import torch

from pipeline.learn.checkpoint import CHECKPOINT_FORMAT, CheckpointError, load_checkpoint
from pipeline.learn.runspec import RunSpec, agent_from_payload
from pipeline.world import keys
from pipeline.world.command import compose_command, compose_foothold
from pipeline.world.env_config import EnvConfig
from pipeline.world.errors import BadInput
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
    timed_step: Callable[[Callable[[], None], object], tuple[Callable[[], object], str]] = field(repr=False)
    """Table V: ``timed_step(rag_update, gait)`` -> (one bare 50 Hz step for one robot, as
    the method computes it from the state it reads; what that step computes)."""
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

    def online_controller(self, true_legs: list, online):
        """The controller with the online selection module (``OnlineSelectionConfig`` ``online``);
        only a meta-SAC policy with a context encoder and the RAG has one."""
        if self.agent is None or not self.spec.method_kwargs()["use_context"] or self.residual != "joint":
            raise BadInput(f"{self.method} has no selection module to run online (it needs a context "
                           "encoder and the RAG); valid: --selection once, or a Ref+MetaRL checkpoint")
        from pipeline.learn.online_adaptation import OnlineAdaptive

        return OnlineAdaptive(self.agent, config=online, true_legs=true_legs)


def _meta_sac_policy(agent, spec: RunSpec, robot: RobotSpec) -> Policy:
    from pipeline.learn.adaptation import Adaptive

    method = spec.method_kwargs()

    def make(true_legs, env_config):
        return Adaptive(agent, adapt_steps=spec.adapt_steps, true_legs=true_legs,
                        use_context=method["use_context"])

    def timed_step(rag_update, gait):
        actor = agent.deterministic_actor().eval()
        obs, z = torch.zeros(1, keys.STATE_DIM), torch.zeros(1, agent.config.latent_dim)
        bound = spec.residual_bound

        def act():
            with torch.inference_mode():
                return actor(obs, z)[0].numpy()
        if spec.residual == "standing":
            return (lambda: compose_command(robot.standing_pose, act(), bound)), "actor"
        if spec.residual == "foothold":
            def foothold():
                rag_update()
                return compose_foothold(gait.foot_targets(), act().reshape(4, 3), bound, robot)
            return foothold, "RAG feet + actor + IK"

        def joint():
            rag_update()
            return compose_command(gait.command(), act(), bound)
        return joint, "RAG + actor"
    oracle = ("the oracle reads the true fault, which a deployed robot does not have"
              if agent.extrinsics is not None else None)
    return Policy(META_SAC, spec, robot, make, timed_step, agent=agent, not_exportable=oracle)


def _meta_sac(payload: dict, urdf: str | None) -> Policy:
    agent, robot, spec = agent_from_payload(payload, urdf)
    return _meta_sac_policy(agent, spec, robot)


def _meta_sac_untrained(config: dict, urdf: str | None) -> Policy:
    from pipeline.learn.agent import Agent

    spec = RunSpec(config)
    return _meta_sac_policy(Agent(spec.agent_config()).eval(), spec, _robot(config, urdf))


def _dt_policy(policy, config: dict, target: float, robot: RobotSpec) -> Policy:
    from pipeline.learn.dt_controller import DTController

    def make(true_legs, env_config):
        return DTController(policy, target_return=target, context=config["context"])

    def timed_step(rag_update, gait):
        k = config["context"]
        window = (torch.zeros(1, k, keys.STATE_DIM), torch.zeros(1, k, 12), torch.zeros(1, k, 1))

        def step():
            rag_update()
            with torch.inference_mode():
                action = policy(*window)[0, -1].numpy()
            return compose_command(gait.command(), action, float(config["residual_bound"]))
        return step, f"RAG + DT over a context of {k} steps"
    return Policy(DT, RunSpec(config), robot, make, timed_step,
                  not_exportable="the deploy loop runs the actor, encoder and recognizer graphs; it "
                                 "keeps no context of past steps and returns-to-go, which the DT reads")


def _dt(payload: dict, urdf: str | None) -> Policy:
    from pipeline.learn.dt_controller import dt_from_payload

    policy, config, target = dt_from_payload(payload)
    return _dt_policy(policy, config, target, _robot(config, urdf))


def _dt_untrained(config: dict, urdf: str | None) -> Policy:
    from pipeline.learn.dt_controller import dt_policy

    return _dt_policy(dt_policy(config).eval(), config, 0.0, _robot(config, urdf))


def _mpc_policy(learner, config: dict, robot: RobotSpec) -> Policy:
    from pipeline.learn.mbrl.runs import make_controller, mpc_step

    def make(true_legs, env_config):
        return make_controller(config, learner, env_config.target_vel)

    def timed_step(rag_update, gait):
        plan = mpc_step(learner, config)

        def step():
            rag_update()
            return compose_command(gait.command(), plan(), float(config["residual_bound"]))
        what = "MPC by CEM" if config["plan_iterations"] > 1 else "MPC by random shooting"
        sequences = (f"{config['candidates']}x{config['plan_iterations']} sequences of "
                     f"{config['horizon']} steps")
        return step, f"RAG + adapt to {config['history']} steps + {what} ({sequences})"
    return Policy(MPC, RunSpec(config), robot, make, timed_step,
                  not_exportable="an MPC policy plans online with its dynamics model (CEM or random "
                                 "shooting over sampled action sequences); the deploy loop runs one "
                                 "feed-forward actor graph")


def _mpc(payload: dict, urdf: str | None) -> Policy:
    from pipeline.learn.mbrl.runs import mpc_from_payload

    learner, config = mpc_from_payload(payload)
    return _mpc_policy(learner, config, _robot(config, urdf))


def _mpc_untrained(config: dict, urdf: str | None) -> Policy:
    from pipeline.learn.mbrl.runs import learner_from_config

    return _mpc_policy(learner_from_config(config).eval(), config, _robot(config, urdf))


def _robot(config: dict, urdf: str | None) -> RobotSpec:
    return make_robot(config.get("robot", "a1"), urdf or config.get("urdf"))


@dataclass(frozen=True)
class Family:
    """How one checkpoint format becomes a ``Policy``."""

    name: str
    load: Callable[[dict, str | None], Policy]
    """(payload, urdf) -> the checkpoint's policy."""
    untrained: Callable[[dict, str | None], Policy]
    """(run config, urdf) -> a policy with fresh weights of the run's sizes (Table V times a
    run whose checkpoint is not committed: a step's cost does not depend on the weights)."""


def families() -> dict[str, Family]:
    """Checkpoint format -> its family (a recipe's ``Config.checkpoint_format`` names one)."""
    from pipeline.learn.dt_controller import DT_FORMAT
    from pipeline.learn.mbrl.runs import MBRL_FORMAT

    return {CHECKPOINT_FORMAT: Family(META_SAC, _meta_sac, _meta_sac_untrained),
            DT_FORMAT: Family(DT, _dt, _dt_untrained),
            MBRL_FORMAT: Family(MPC, _mpc, _mpc_untrained)}


def load_policy(path: str, urdf: str | None = None) -> Policy:
    """The policy of any recipe's checkpoint; ``CheckpointError`` (one line) on a bad file."""
    known = families()
    payload = load_checkpoint(path, expected=tuple(known))
    return known[payload["format"]].load(payload, urdf)


def untrained_policy(config: dict, checkpoint_format: str, urdf: str | None = None) -> Policy:
    """The policy a run of ``config`` would have, with fresh weights (Table V without the
    checkpoint)."""
    return families()[checkpoint_format].untrained(config, urdf)


def require_exportable(policy: Policy, path: str) -> None:
    if policy.not_exportable:
        raise CheckpointError(f"checkpoint {path} is a {policy.family} checkpoint ({policy.method}); "
                              f"it cannot be exported: {policy.not_exportable}")
