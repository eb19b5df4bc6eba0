"""Actor pi_omega(a | s_noisy, z): a TanhNormal over the bounded joint residual."""

from __future__ import annotations

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal


class ActorCore(nn.Module):
    """Plain core: (observation, z) -> (loc, scale) of the pre-tanh Gaussian."""

    def __init__(self, obs_dim: int, latent_dim: int, action_dim: int,
                 hidden: tuple[int, ...] = (300, 300, 300)):
        super().__init__()
        self.net = MLP(in_features=obs_dim + latent_dim, out_features=2 * action_dim,
                       num_cells=list(hidden), activation_class=nn.ReLU)
        self.extract = NormalParamExtractor(scale_mapping="biased_softplus_1.0", scale_lb=1e-4)

    def forward(self, observation: torch.Tensor, z: torch.Tensor):
        return self.extract(self.net(torch.cat([observation, z], -1)))


class DeterministicActor(nn.Module):
    """The exported policy: the TanhNormal's deterministic action, ``bound * tanh(loc)``."""

    def __init__(self, core: ActorCore, bound: float):
        super().__init__()
        self.core, self.bound = core, bound

    def forward(self, observation: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        loc, _ = self.core(observation, z)
        return self.bound * torch.tanh(loc)


def make_actor(obs_dim: int, latent_dim: int, action_dim: int, bound: float,
               hidden: tuple[int, ...] = (300, 300, 300), *, obs_key: str = "observation_actor",
               z_key: str = "z", action_key: str = "action") -> ProbabilisticActor:
    core = TensorDictModule(ActorCore(obs_dim, latent_dim, action_dim, hidden),
                            in_keys=[obs_key, z_key], out_keys=["loc", "scale"])
    return ProbabilisticActor(
        core, in_keys=["loc", "scale"], out_keys=[action_key], distribution_class=TanhNormal,
        distribution_kwargs={"low": -bound, "high": bound}, return_log_prob=False,
        default_interaction_type="random")
