"""The loss a recipe trains with (``--loss meta_sac|redq``) and its optimizer."""

from __future__ import annotations

import torch

from pipeline.meta_sac import MetaSACLoss
from pipeline.redq import REDQAgentLoss

LOSSES = ("meta_sac", "redq")


def make_loss(cfg, agent) -> torch.nn.Module:
    """``cfg``: a recipe config (its loss, gamma, alpha, bound and context fields)."""
    common = dict(actor=agent.actor, qvalue=agent.qvalue, gamma=cfg.gamma, alpha_init=cfg.alpha_init,
                  fixed_alpha=cfg.fixed_alpha, action_bound=cfg.residual_bound,
                  reward_scale=cfg.reward_scale)
    if cfg.loss == "redq":
        return REDQAgentLoss(latent_dim=cfg.latent_dim, **common)
    return MetaSACLoss(value=agent.value, encoder=agent.encoder, recognizer=agent.recognizer,
                       kl_weight=cfg.kl_weight, recognizer_trains_encoder=cfg.recognizer_trains_encoder,
                       use_context=cfg.use_context, **common)


def make_optimizer(loss: torch.nn.Module, actor: torch.nn.Module, *, lr: float,
                   actor_lr: float) -> torch.optim.Adam:
    """One Adam over every loss parameter: the actor's at ``actor_lr``, the rest at ``lr``."""
    actor_ids = {id(p) for p in actor.parameters()}
    return torch.optim.Adam([
        {"params": [p for p in loss.parameters() if id(p) in actor_ids], "lr": actor_lr},
        {"params": [p for p in loss.parameters() if id(p) not in actor_ids], "lr": lr}])
