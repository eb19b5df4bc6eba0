"""The Decision Transformer policy (ref. [17]): TorchRL's ``DTActor`` (a GPT-2 built from a
config, never from a hub) with the scalings a locomotion dataset needs around it.

The core maps (observations, actions, returns-to-go) over a context of K steps to an action
at every step: observations are standardised with the dataset's mean and std, actions enter
divided by the residual bound and leave as ``bound * tanh(.)`` (the same bounded residual
every method here writes), returns-to-go enter divided by ``return_scale``.
"""

from __future__ import annotations

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import DecisionTransformer, DTActor

from pipeline.world import keys


class DTPolicy(nn.Module):
    """Plain core: (observation [.., K, obs], action [.., K, act], return_to_go [.., K, 1]) -> action."""

    def __init__(self, obs_dim: int, action_dim: int, *, bound: float, return_scale: float,
                 embed: int = 128, layers: int = 3, heads: int = 1, context: int = 20, dropout: float = 0.1):
        super().__init__()
        config = DecisionTransformer.DTConfig(n_embd=embed, n_layer=layers, n_head=heads, n_inner=4 * embed,
                                              activation="relu", n_positions=3 * context,
                                              resid_pdrop=dropout, attn_pdrop=dropout)
        # GPT2Config warns about its text-token ids, which a DT never uses: keep the console clean.
        from transformers.utils import logging as hf_logging

        verbosity = hf_logging.get_verbosity()
        hf_logging.set_verbosity_error()
        try:
            self.dt = DTActor(state_dim=obs_dim, action_dim=action_dim, transformer_config=config)
        finally:
            hf_logging.set_verbosity(verbosity)
        self.bound, self.return_scale, self.context = float(bound), float(return_scale), int(context)
        self.register_buffer("obs_mean", torch.zeros(obs_dim))
        self.register_buffer("obs_std", torch.ones(obs_dim))

    def set_normalizer(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        self.obs_mean.copy_(mean)
        self.obs_std.copy_(std.clamp_min(1e-3))

    def forward(self, observation: torch.Tensor, action: torch.Tensor, return_to_go: torch.Tensor):
        out = self.dt((observation - self.obs_mean) / self.obs_std, action / self.bound,
                      return_to_go / self.return_scale)
        return self.bound * torch.tanh(out)


def make_dt_module(policy: DTPolicy) -> TensorDictModule:
    """The core as a TensorDict module: reads the dataset's keys, writes ``keys.ACTION_PRED``."""
    return TensorDictModule(policy, in_keys=[keys.OBSERVATION_ACTOR, keys.ACTION, keys.RETURN_TO_GO],
                            out_keys=[keys.ACTION_PRED])
