"""Meta-SAC (eqs. 2-7 and 17): the loss of ``pipeline.learn.meta_sac`` in the critic form ``--critic``
names, trained with the context encoder and recognizer (or z = 0 with ``--no-use-context``)."""

from __future__ import annotations

import torch

from pipeline.learn.algorithms import Algorithm, register
from pipeline.learn.critic_forms import critic_nets
from pipeline.learn.meta_sac import MetaSACLoss


@register
class MetaSAC(Algorithm):
    name = "meta_sac"

    def build_loss(self, cfg, agent) -> torch.nn.Module:
        nets, subset = critic_nets(cfg.critic, cfg.num_critics, cfg.critic_subset)
        return MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                           recognizer=agent.recognizer, gamma=cfg.gamma, alpha_init=cfg.alpha_init,
                           fixed_alpha=cfg.fixed_alpha, action_bound=cfg.residual_bound,
                           reward_scale=cfg.reward_scale, kl_weight=cfg.kl_weight,
                           recognizer_trains_encoder=cfg.recognizer_trains_encoder,
                           use_context=cfg.use_context,
                           critic=cfg.critic, num_qvalue_nets=nets, sub_sample_len=subset,
                           loss_reductions=cfg.loss_reductions, extrinsics=agent.extrinsics)
