"""What a run's saved config (a plain dict) means: agent, robot, tasks, evaluation settings.

Recipes own their config dataclass; checkpoints store it as a dict, so evaluation and
rollouts rebuild a run from the dict alone and never import a recipe.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.checkpoint import load_checkpoint
from pipeline.learn.tasks import heading, split_cases, task_splits, validation_split
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND
from pipeline.world.env_config import EnvConfig
from pipeline.world.robots import make_robot
from pipeline.world.sim import SimConfig


@dataclass(frozen=True)
class RunSpec:
    """The parts of a run's config that evaluation needs."""

    config: dict

    def splits(self) -> dict[str, tuple[str, ...]]:
        return task_splits(self.config["experiment"])

    def validation(self) -> dict | None:
        """The validation split the run's evaluation reports (``tasks.validation_split``)."""
        return validation_split(self.config["experiment"])

    def split_cases(self) -> dict | None:
        """Per split, the evaluation's cases where the experiment has its own (``tasks.split_cases``);
        None: Fig. 3's for every split."""
        return split_cases(self.config["experiment"])

    def evaluation(self) -> dict:
        """What ``evaluation.evaluate.evaluate`` runs the experiment on, in its keywords: the splits,
        the validation split, each split's own cases and the evaluation env. One place, so every
        recipe and ``pipeline.evaluate`` evaluate an experiment alike."""
        return {"splits": self.splits(), "validation": self.validation(), "split_cases": self.split_cases(),
                "env_config": self.eval_env_config()}

    @property
    def adapt_steps(self) -> int:
        return int(self.config["adapt_steps"])

    @property
    def command_ramp(self) -> bool:
        """Whether the run trained with the command ramped over the substeps (old runs: held)."""
        return bool(self.config.get("command_ramp", False))

    def eval_env_config(self) -> EnvConfig:
        c = self.config
        sim = SimConfig(terrain=c.get("terrain", "flat"), command_ramp=self.command_ramp)
        return EnvConfig(sim=sim, episode_seconds=c["eval_seconds"], speed=c["speed"],
                         heading=heading(c["experiment"]))

    @property
    def method(self) -> str:
        """The method's label (old meta-SAC checkpoints have none: Ref+MetaRL)."""
        return self.config.get("method", "Ref+MetaRL")

    @property
    def fault_kind(self) -> str:
        """The fault kind the run trained on (runs from before the field: stuck)."""
        return self.config.get("fault_kind", "stuck")

    @property
    def residual(self) -> str:
        return self.config.get("residual", "joint")

    @property
    def residual_bound(self) -> float:
        return float(self.config.get("residual_bound", DEFAULT_RESIDUAL_BOUND))

    def method_kwargs(self) -> dict:
        """How ``evaluation.evaluate.evaluate`` runs this run's policy (old checkpoints: meta-SAC)."""
        return {"adapt_steps": self.adapt_steps, "method": self.method,
                "use_context": bool(self.config.get("use_context", True)), "residual": self.residual,
                "residual_bound": self.residual_bound}

    def agent_config(self) -> AgentConfig:
        names = {f.name for f in fields(AgentConfig)}
        values = {k: (tuple(v) if isinstance(v, list) else v) for k, v in self.config.items() if k in names}
        if not self.config.get("use_context", True):
            # No context, no encoder input to shape: the unused encoder keeps the raw size, so
            # the random init of everything built after it (and the run) is as before the
            # normalized_delta default.
            values["encoder_inputs"] = "raw"
        return AgentConfig(**values)


def agent_from_checkpoint(path: str, urdf: str | None = None):
    """(agent with the checkpoint's weights, robot spec, RunSpec); ``CheckpointError`` on a bad file."""
    return agent_from_payload(load_checkpoint(path), urdf)


def agent_from_payload(payload: dict, urdf: str | None = None):
    """``agent_from_checkpoint`` of a checkpoint already loaded."""
    spec = RunSpec(payload["config"])
    robot = make_robot(spec.config["robot"], urdf or spec.config.get("urdf"))
    agent = Agent(spec.agent_config())
    agent.load_state_dict(payload["agent"])
    agent.eval()
    return agent, robot, spec
