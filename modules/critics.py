"""Twin critics Q_theta(s, a, z) and the value network V_psi(s, z), on the clean state."""

from __future__ import annotations

import torch
from torch import nn
from torchrl.modules import MLP, ValueOperator

from modules.fp32_output import keep_output_fp32
from pipeline.world import keys


class QCore(nn.Module):
    def __init__(self, obs_dim: int, action_dim: int, latent_dim: int,
                 hidden: tuple[int, ...] = (300, 300, 300)):
        super().__init__()
        self.net = keep_output_fp32(MLP(in_features=obs_dim + action_dim + latent_dim, out_features=1,
                                        num_cells=list(hidden), activation_class=nn.ReLU))

    def forward(self, observation, action, z):
        return self.net(torch.cat([observation, action, z], -1))


class VCore(nn.Module):
    def __init__(self, obs_dim: int, latent_dim: int, hidden: tuple[int, ...] = (300, 300, 300)):
        super().__init__()
        self.net = keep_output_fp32(MLP(in_features=obs_dim + latent_dim, out_features=1,
                                        num_cells=list(hidden), activation_class=nn.ReLU))

    def forward(self, observation, z):
        return self.net(torch.cat([observation, z], -1))


def make_qvalue(obs_dim: int, action_dim: int, latent_dim: int, hidden=(300, 300, 300), *,
                obs_key: str = keys.OBSERVATION, z_key: str = keys.Z) -> ValueOperator:
    """One Q network; the SAC loss makes the twin (``num_qvalue_nets=2``) from it."""
    return ValueOperator(QCore(obs_dim, action_dim, latent_dim, hidden),
                         in_keys=[obs_key, keys.ACTION, z_key], out_keys=[keys.STATE_ACTION_VALUE])


def make_value(obs_dim: int, latent_dim: int, hidden=(300, 300, 300), *,
               obs_key: str = keys.OBSERVATION, z_key: str = keys.Z) -> ValueOperator:
    return ValueOperator(VCore(obs_dim, latent_dim, hidden), in_keys=[obs_key, z_key],
                         out_keys=[keys.STATE_VALUE])
