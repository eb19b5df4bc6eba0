"""The loss registry (``--loss NAME``) and the optimizer every loss trains with.

A new loss is a module with a class taking the agent's networks plus one builder here
and one ``LOSSES`` entry; ``forward(batch, context, legs)`` returns a TensorDict of
``loss_*`` terms and ``target_updater(tau)`` its target-network updater.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from pipeline.learn.critic_forms import critic_nets
from pipeline.learn.meta_sac import MetaSACLoss
from pipeline.learn.redq import REDQAgentLoss


def _common(cfg, agent) -> dict:
    return dict(actor=agent.actor, qvalue=agent.qvalue, gamma=cfg.gamma, alpha_init=cfg.alpha_init,
                fixed_alpha=cfg.fixed_alpha, action_bound=cfg.residual_bound, reward_scale=cfg.reward_scale)


def _meta_sac(cfg, agent) -> torch.nn.Module:
    nets, subset = critic_nets(cfg.critic, cfg.num_critics, cfg.critic_subset)
    return MetaSACLoss(value=agent.value, encoder=agent.encoder, recognizer=agent.recognizer,
                       kl_weight=cfg.kl_weight, recognizer_trains_encoder=cfg.recognizer_trains_encoder,
                       use_context=cfg.use_context, critic=cfg.critic, num_qvalue_nets=nets,
                       sub_sample_len=subset, loss_reductions=cfg.loss_reductions, **_common(cfg, agent))


def _redq(cfg, agent) -> torch.nn.Module:
    return REDQAgentLoss(latent_dim=cfg.latent_dim, num_qvalue_nets=cfg.num_critics,
                         sub_sample_len=cfg.critic_subset, **_common(cfg, agent))


LOSSES: dict[str, Callable] = {
    "meta_sac": _meta_sac,
    "redq": _redq,
}
"""Loss name -> builder ``(recipe config, agent) -> loss module``."""


def make_loss(cfg, agent) -> torch.nn.Module:
    """``cfg``: a recipe config (its loss, gamma, alpha, bound and context fields)."""
    return LOSSES[cfg.loss](cfg, agent)


def make_optimizer(loss: torch.nn.Module, actor: torch.nn.Module, *, lr: float,
                   actor_lr: float, adam: str = "default") -> torch.optim.Adam:
    """One Adam over every loss parameter: the actor's at ``actor_lr``, the rest at ``lr``;
    ``adam`` picks the implementation (``pipeline.learn.update.ADAM_KINDS``)."""
    actor_ids = {id(p) for p in actor.parameters()}
    return torch.optim.Adam([
        {"params": [p for p in loss.parameters() if id(p) in actor_ids], "lr": actor_lr},
        {"params": [p for p in loss.parameters() if id(p) not in actor_ids], "lr": lr}],
        foreach=True if adam == "foreach" else None, fused=True if adam == "fused" else None)
