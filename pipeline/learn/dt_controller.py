"""The Decision Transformer at run time: a controller for ``run_episodes`` that keeps a
rolling context of its own last K steps, and its checkpoint.

At each step the context holds, oldest first, the last K observations, the actions taken
at the K - 1 steps before this one (the current step's slot is zero: a state token comes
before its action token, so the model never reads it) and the returns-to-go, the first the
target return and each next one the previous minus the reward received (the DT paper's
rule). The RAG's reference leg stays FL (no recognizer), as for every method without one.
"""

from __future__ import annotations

import torch

from modules.decision_transformer import DTPolicy
from pipeline.envs.stack import find_rag
from pipeline.world import keys

DT_FORMAT = "motorstuck/decision-transformer/1"


class DTController:
    name = "dt"

    def __init__(self, policy: DTPolicy, *, target_return: float, context: int | None = None):
        self.policy, self.target_return = policy.eval(), float(target_return)
        self.context = int(context or policy.context)

    def reset(self, env) -> None:
        self.rag = find_rag(env)
        n = env.batch_size.numel()
        for i in range(n if self.rag is not None else 0):
            self.rag.set_reference_leg("FL", index=i)
        self.observations: list[torch.Tensor] = []
        self.actions: list[torch.Tensor] = []
        self.returns: list[torch.Tensor] = []
        self.next_return = torch.full((n, 1), self.target_return)

    def window(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The model's input now: (observations, actions, returns-to-go), each [robots, <= K, dim]."""
        return (torch.stack(self.observations, -2), torch.stack(self.actions, -2),
                torch.stack(self.returns, -2))

    @torch.no_grad()
    def act(self, td):
        obs = td[keys.OBSERVATION_ACTOR]
        self.observations.append(obs)
        self.actions.append(torch.zeros(*obs.shape[:-1], self.policy.dt.action_layer.out_features))
        self.returns.append(self.next_return.clone())
        for items in (self.observations, self.actions, self.returns):
            del items[:-self.context]
        action = self.policy(*self.window())[..., -1, :]
        self.actions[-1] = action
        return td.set(keys.ACTION, action)

    def observe(self, td, env) -> None:
        self.next_return = self.next_return - td[keys.NEXT, keys.REWARD].reshape(self.next_return.shape)

    def summary(self) -> list[dict]:
        legs = self.rag.reference_legs if self.rag is not None else [None] * len(self.next_return)
        return [{"reference_leg": leg} for leg in legs]


def dt_policy(config: dict, obs_dim: int = keys.STATE_DIM, action_dim: int = 12) -> DTPolicy:
    """An untrained DT with a run config's sizes."""
    return DTPolicy(obs_dim, action_dim, bound=config["residual_bound"], return_scale=config["return_scale"],
                    embed=config["embed"], layers=config["layers"], heads=config["heads"],
                    context=config["context"], dropout=config["dropout"])


def dt_from_payload(payload: dict) -> tuple[DTPolicy, dict, float]:
    """(policy with a loaded checkpoint's weights, the run's config, its target return)."""
    policy = dt_policy(payload["config"])
    policy.load_state_dict(payload["policy"])
    return policy.eval(), payload["config"], float(payload["target_return"])
