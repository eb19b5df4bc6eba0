"""REDQ (Chen et al. 2021) on the same batches as meta-SAC, from TorchRL's ``REDQLoss``.

An ensemble of Q nets (10), a random subset of 2 in each target, no value net, no
encoder: z is held at 0 so the actor and Q modules are the meta-SAC ones. Where
TorchRL's defaults differ from what the comparison needs:

* ``min_alpha`` defaults to 0.1; the learned alpha starts at the recipe's
  ``alpha_init`` (1e-3), below that floor, so the floor is lowered to 1e-6.
  (With alpha 0.1 the entropy bonus grew the exploration noise until the robots
  fell, see the tried-changes table in docs/meta-sac.md.)
* Loss function: L2, as for meta-SAC (TorchRL defaults to smooth-L1).
* Target entropy: the same bound-scaled target as meta-SAC, dim(A) (log b - 1).
* Asymmetric inputs: ``REDQLoss.forward`` keeps only the actor's in_keys before it
  evaluates Q, so the clean ``observation`` the critics read would be dropped. The
  actor is wrapped to list it as an input it ignores (same core and parameters).
* Gradient steps per round are the recipe's, as for every method: REDQ's high
  update-to-data ratio (20) is not used, so all methods get the same compute.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import ProbabilisticActor, TanhNormal
from torchrl.objectives import REDQLoss, SoftUpdate

from pipeline.learn.algorithms import Algorithm, IgnoresCriticObservation, register
from pipeline.world import keys
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND
from pipeline.world.errors import ConfigError


def _actor_listing_critic_inputs(actor: ProbabilisticActor, bound: float) -> ProbabilisticActor:
    core = actor.module[0].module  # the ActorCore of modules.actor.make_actor
    module = TensorDictModule(IgnoresCriticObservation(core), in_keys=[*actor.module[0].in_keys,
                              keys.OBSERVATION], out_keys=list(actor.module[0].out_keys))
    return ProbabilisticActor(module, in_keys=[keys.LOC, keys.SCALE], out_keys=[keys.ACTION],
                              distribution_class=TanhNormal,
                              distribution_kwargs={"low": -bound, "high": bound}, return_log_prob=False,
                              default_interaction_type="random")


class REDQAgentLoss(nn.Module):
    """``forward(batch [T, B], context, legs)`` -> ``loss_qvalue``, ``loss_actor``, ``loss_alpha``."""

    def __init__(self, *, actor, qvalue, latent_dim: int, gamma: float = 0.99, alpha_init: float = 1e-3,
                 fixed_alpha: bool = False, action_dim: int = 12,
                 action_bound: float = DEFAULT_RESIDUAL_BOUND,
                 reward_scale: float = 1.0, num_qvalue_nets: int = 10, sub_sample_len: int = 2):
        super().__init__()
        self.latent_dim, self.reward_scale = latent_dim, reward_scale
        actor = _actor_listing_critic_inputs(actor, action_bound)
        self.redq = REDQLoss(actor_network=actor, qvalue_network=qvalue, num_qvalue_nets=num_qvalue_nets,
                             sub_sample_len=sub_sample_len, loss_function="l2", alpha_init=alpha_init,
                             min_alpha=1e-6, max_alpha=10.0, fixed_alpha=fixed_alpha,
                             target_entropy=action_dim * (math.log(action_bound) - 1.0))
        self.redq.make_value_estimator(gamma=gamma)
        # TorchRL registers the target-entropy buffer on first use, so a trained loss's state dict
        # has a key a fresh one lacks and a resumed run failed to load it: register it now.
        _ = self.redq.target_entropy

    def target_updater(self, tau: float) -> SoftUpdate:
        return SoftUpdate(self.redq, tau=tau)

    def forward(self, batch: TensorDictBase, context: torch.Tensor, legs: torch.Tensor) -> TensorDict:
        flat = batch.reshape(-1).clone(False)
        flat.set((keys.NEXT, keys.REWARD), flat.get((keys.NEXT, keys.REWARD)) * self.reward_scale)
        z = torch.zeros(flat.shape[0], self.latent_dim)
        flat.set(keys.Z, z)
        flat.set((keys.NEXT, keys.Z), z)
        out = self.redq(flat)
        return TensorDict({"loss_qvalue": out["loss_qvalue"], "loss_actor": out["loss_actor"],
                           "loss_alpha": out["loss_alpha"], "alpha": out["alpha"],
                           "entropy": out["entropy"]}, batch_size=[])


@register
class REDQ(Algorithm):
    name = "redq"
    trains_context = False

    @classmethod
    def check_config(cls, cfg) -> None:
        super().check_config(cfg)
        if cfg.critic_subset > cfg.num_critics:
            raise ConfigError(f"critic-subset {cfg.critic_subset} is more than num-critics "
                              f"{cfg.num_critics}; "
                              "valid: critic-subset <= num-critics")

    def build_loss(self, cfg, agent) -> torch.nn.Module:
        return REDQAgentLoss(actor=agent.actor, qvalue=agent.qvalue, latent_dim=cfg.latent_dim,
                             gamma=cfg.gamma, alpha_init=cfg.alpha_init, fixed_alpha=cfg.fixed_alpha,
                             action_bound=cfg.residual_bound, reward_scale=cfg.reward_scale,
                             num_qvalue_nets=cfg.num_critics, sub_sample_len=cfg.critic_subset)
