"""TD3 (Fujimoto et al. 2018) on the RAG residual, from TorchRL's ``TD3Loss``: a deterministic
actor, Gaussian exploration noise, twin critics with clipped target-policy noise, and the actor
and target nets updated every ``policy_delay`` critic steps. No context encoder: z is held at 0.

The actor is the agent's: ``b tanh(loc)`` of the shared ``ActorCore`` (its scale output is
unused), so evaluation, export and deploy run it as they run every model-free method's
deterministic actor. Where TorchRL's defaults differ from what the comparison needs:

* Asymmetric inputs: ``TD3Loss`` keeps only the actor's in_keys before it evaluates Q, so the
  clean ``observation`` the critics read would be dropped; the actor lists it as an input it
  ignores (``IgnoresCriticObservation``, as ``redq.py``'s does).
* The noises are fractions of the residual's bound b (TD3's are of a unit max action):
  exploration ``exploration_noise`` b, target noise ``policy_noise`` b clipped at ``noise_clip`` b.
* Loss function: L2, as for meta-SAC (TorchRL defaults to smooth-L1). The optimizer, learning
  rates, gradient steps per round and Polyak rate are the recipe's, as for every method.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import AdditiveGaussianModule
from torchrl.objectives import SoftUpdate, TD3Loss

from pipeline.learn.algorithms import Algorithm, IgnoresCriticObservation, register
from pipeline.world import keys
from pipeline.world.errors import ConfigError

FIELDS = ("exploration_noise", "policy_noise", "noise_clip", "policy_delay")
"""The config fields TD3 reads beyond every model-free recipe's (``recipes/td3.py`` declares them)."""


class TD3AgentLoss(nn.Module):
    """``forward(batch [T, B], context, legs, actor_step=True)`` -> ``loss_qvalue`` (and ``loss_actor``)."""

    def __init__(self, agent, *, gamma: float, bound: float, reward_scale: float, policy_noise: float,
                 noise_clip: float):
        super().__init__()
        self.latent_dim, self.reward_scale = agent.config.latent_dim, reward_scale
        actor = TensorDictModule(IgnoresCriticObservation(agent.deterministic_actor()),
                                 in_keys=[keys.OBSERVATION_ACTOR, keys.Z, keys.OBSERVATION],
                                 out_keys=[keys.ACTION])
        self.td3 = TD3Loss(actor_network=actor, qvalue_network=agent.qvalue, bounds=(-bound, bound),
                           num_qvalue_nets=2, policy_noise=policy_noise * bound,
                           noise_clip=noise_clip * bound, loss_function="l2")
        self.td3.make_value_estimator(gamma=gamma)
        self.register_buffer("steps", torch.zeros((), dtype=torch.long))
        """Critic steps so far: the delay counts them, and a resumed run goes on counting."""

    def target_updater(self, tau: float) -> SoftUpdate:
        return SoftUpdate(self.td3, tau=tau)

    def forward(self, batch: TensorDictBase, context, legs, actor_step: bool = True) -> TensorDict:
        flat = batch.reshape(-1).clone(False)
        flat.set((keys.NEXT, keys.REWARD), flat.get((keys.NEXT, keys.REWARD)) * self.reward_scale)
        z = torch.zeros(flat.shape[0], self.latent_dim)
        flat.set(keys.Z, z)
        flat.set((keys.NEXT, keys.Z), z)
        loss_q, meta = self.td3.value_loss(flat)
        out = {"loss_qvalue": loss_q, "q_mean": meta["pred_value"].mean()}
        if actor_step:  # the delayed steps alone pay for the actor's pass
            out["loss_actor"] = self.td3.actor_loss(flat)[0]
        return TensorDict(out, batch_size=[])


@register
class TD3(Algorithm):
    name = "td3"
    trains_context = False

    @classmethod
    def check_config(cls, cfg) -> None:
        super().check_config(cfg)
        missing = [f for f in FIELDS if not hasattr(cfg, f)]
        if missing:
            raise ConfigError(f"loss td3 reads {', '.join(missing)}, which this recipe has not; valid: "
                              "python -m recipes.td3")

    def build_loss(self, cfg, agent) -> nn.Module:
        return TD3AgentLoss(agent, gamma=cfg.gamma, bound=cfg.residual_bound, reward_scale=cfg.reward_scale,
                            policy_noise=cfg.policy_noise, noise_clip=cfg.noise_clip)

    def exploration_policy(self) -> TensorDictSequential:
        """The deterministic actor plus N(0, (exploration_noise b)^2), clipped to the bound."""
        bound = self.cfg.residual_bound
        actor = TensorDictModule(self.agent.deterministic_actor(), in_keys=[keys.OBSERVATION_ACTOR, keys.Z],
                                 out_keys=[keys.ACTION])
        noise = AdditiveGaussianModule(Bounded(-bound, bound, shape=(12,)), sigma_init=1.0, sigma_end=1.0,
                                       std=self.cfg.exploration_noise * bound)
        return TensorDictSequential(actor, noise)

    def update(self, batch, context, legs, *, actor: bool = True, **extra):
        self.loss.steps += 1
        delayed = int(self.loss.steps) % self.cfg.policy_delay == 0  # TD3: actor and targets every d steps
        return self.step(batch, context, legs, actor=actor and delayed, targets=delayed,
                         actor_step=actor and delayed, **extra)
