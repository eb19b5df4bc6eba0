"""Actor pi_omega(a | s_noisy, z): a TanhNormal over the bounded joint residual."""

from __future__ import annotations

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal

from modules.fp32_output import keep_output_fp32
from pipeline.world import keys


class ActorCore(nn.Module):
    """Plain core: (observation, z) -> (loc, scale) of the pre-tanh Gaussian.

    It starts close to the RAG: a near-zero mean and a pre-tanh scale of
    ``init_scale`` (0.2: about 0.06 rad of residual noise with a 0.3 rad bound), so
    early episodes are mostly positive samples, the point of residual learning
    (section III-C). A unit scale starts with +-0.3 rad of noise on every joint at
    50 Hz, and the robots mostly fall.
    """

    def __init__(self, obs_dim: int, latent_dim: int, action_dim: int,
                 hidden: tuple[int, ...] = (300, 300, 300), init_scale: float = 0.2):
        super().__init__()
        self.net = keep_output_fp32(MLP(in_features=obs_dim + latent_dim, out_features=2 * action_dim,
                                        num_cells=list(hidden), activation_class=nn.ReLU))
        last = self.net[-1]
        with torch.no_grad():
            last.weight.mul_(0.01)
            last.bias.zero_()
        self.extract = NormalParamExtractor(scale_mapping=f"biased_softplus_{init_scale}", scale_lb=1e-4)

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
               hidden: tuple[int, ...] = (300, 300, 300), *, obs_key: str = keys.OBSERVATION_ACTOR,
               z_key: str = keys.Z, action_key: str = keys.ACTION) -> ProbabilisticActor:
    core = TensorDictModule(ActorCore(obs_dim, latent_dim, action_dim, hidden),
                            in_keys=[obs_key, z_key], out_keys=[keys.LOC, keys.SCALE])
    return ProbabilisticActor(
        core, in_keys=[keys.LOC, keys.SCALE], out_keys=[action_key], distribution_class=TanhNormal,
        distribution_kwargs={"low": -bound, "high": bound}, return_log_prob=False,
        default_interaction_type="random")
