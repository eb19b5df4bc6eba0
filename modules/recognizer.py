"""Recognition network: z to logits over the four legs (which one is injured), eq. (17)."""

from __future__ import annotations

from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import MLP

from modules.fp32_output import keep_output_fp32
from pipeline.world import keys


class Recognizer(nn.Module):
    """Plain core: ``z`` (..., latent) -> leg logits (..., 4)."""

    def __init__(self, latent_dim: int = 5, hidden: tuple[int, ...] = (200, 200, 200), num_legs: int = 4):
        super().__init__()
        self.net = keep_output_fp32(MLP(in_features=latent_dim, out_features=num_legs,
                                        num_cells=list(hidden), activation_class=nn.ReLU))

    def forward(self, z):
        return self.net(z)


def make_recognizer(latent_dim: int = 5, hidden: tuple[int, ...] = (200, 200, 200), *,
                    in_key: str = keys.Z, out_key: str = keys.LEG_LOGITS) -> TensorDictModule:
    return TensorDictModule(Recognizer(latent_dim, hidden), in_keys=[in_key], out_keys=[out_key])
