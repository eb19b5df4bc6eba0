"""The oracle's extrinsics network (RMA's teacher encoder): the true fault's vector to a latent z."""

from __future__ import annotations

from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import MLP

from modules.fp32_output import keep_output_fp32
from pipeline.world import keys


class Extrinsics(nn.Module):
    """Plain core: ``fault_vector`` (..., fault_dim) -> z (..., latent), unbounded like the
    encoder's posterior mean; trained end to end by the critic loss, as the encoder is."""

    def __init__(self, fault_dim: int, latent_dim: int = 5, hidden: tuple[int, ...] = (64, 64)):
        super().__init__()
        self.latent_dim = latent_dim
        self.net = keep_output_fp32(MLP(in_features=fault_dim, out_features=latent_dim,
                                        num_cells=list(hidden), activation_class=nn.ReLU))

    def forward(self, fault_vector):
        return self.net(fault_vector)


def make_extrinsics(core: Extrinsics, *, in_key: str = keys.FAULT_VECTOR,
                    out_key: str = keys.Z) -> TensorDictModule:
    """The core as the TensorDict module a collector runs before the actor (it writes z)."""
    return TensorDictModule(core, in_keys=[in_key], out_keys=[out_key])
