"""Episodes of a trained policy with what it saw and did at each step: the Decision
Transformer's dataset is made of its per-task experts' episodes."""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict

from pipeline.evaluation.policy_rollout import checkpoint_episodes
from pipeline.learn.dt_dataset import returns_to_go
from pipeline.learn.runspec import agent_from_checkpoint
from pipeline.world import keys
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import NUM_LEVELS, task_fault


class Recorder:
    """Wraps a ``run_episodes`` controller and keeps what the policy saw and did at each step."""

    def __init__(self, inner):
        self.inner = inner

    def reset(self, env) -> None:
        self.inner.reset(env)
        self.observations: list[torch.Tensor] = []
        self.actions: list[torch.Tensor] = []

    def act(self, td):
        td = self.inner.act(td)
        self.observations.append(td[keys.OBSERVATION_ACTOR].clone())
        self.actions.append(td[keys.ACTION].clone())
        return td

    def observe(self, td, env) -> None:
        self.inner.observe(td, env)

    def summary(self) -> list[dict]:
        return self.inner.summary()


def expert_episodes(checkpoint: str, task: str, *, episodes: int, config: EnvConfig,
                    seed: int, kind: str = "stuck") -> tuple[list[TensorDict], list[float]]:
    """``episodes`` episodes of the expert in ``checkpoint`` on ``task``, one robot each, the
    stuck angles drawn from the curriculum's levels in turn (0, 1, .., 4, 0, ..); returns
    one TensorDict [steps] per episode and the episodes' returns."""
    agent, robot, spec = agent_from_checkpoint(checkpoint)
    rng = np.random.default_rng(seed)
    faults = [task_fault(task, i % NUM_LEVELS, rng, kind) for i in range(episodes)]
    out, recorder = checkpoint_episodes(agent, spec, robot, faults, config, seed=seed, use_context=False,
                                        wrap=Recorder)
    observations, actions = torch.stack(recorder.observations, 1), torch.stack(recorder.actions, 1)
    pieces, returns = [], []
    for i, (data, _) in enumerate(out):
        steps = len(data["reward"])
        reward = torch.as_tensor(data["reward"], dtype=torch.float32)[:, None]
        pieces.append(TensorDict({
            keys.OBSERVATION_ACTOR: observations[i, :steps], keys.ACTION: actions[i, :steps],
            keys.REWARD: reward,
            keys.RETURN_TO_GO: torch.as_tensor(returns_to_go(data["reward"]), dtype=torch.float32)[:, None],
            keys.EPISODE_STEP: torch.arange(steps),
        }, batch_size=[steps]))
        returns.append(float(reward.sum()))
    return pieces, returns
