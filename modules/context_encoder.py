"""Context encoder E_phi: transitions (s, a, r, s') to a Gaussian over the task latent z.

Eq. (1), read as in PEARL (READING-NOTES): each transition gives a Gaussian
(mean, variance); z's posterior is their product (precision-weighted mean, summed
precisions), so it does not depend on the order of the context.
"""

from __future__ import annotations

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import MLP

from pipeline.world import keys

MIN_VAR = 1e-7


def product_of_gaussians(loc: torch.Tensor, var: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Combine per-transition Gaussians over dim -2 (the context): returns (loc, var)."""
    var = var.clamp_min(MIN_VAR)
    post_var = 1.0 / torch.reciprocal(var).sum(-2)
    post_loc = post_var * (loc / var).sum(-2)
    return post_loc, post_var


def kl_to_standard_normal(loc: torch.Tensor, var: torch.Tensor) -> torch.Tensor:
    """KL(N(loc, diag var) || N(0, I)), summed over the latent dimension."""
    return 0.5 * (var + loc.pow(2) - 1.0 - var.log()).sum(-1)


class ContextEncoder(nn.Module):
    """Plain core: ``context`` (..., N, transition_dim) -> posterior ``(loc, var)`` (..., latent)."""

    def __init__(self, transition_dim: int, latent_dim: int = 5,
                 hidden: tuple[int, ...] = (200, 200, 200)):
        super().__init__()
        self.latent_dim = latent_dim
        self.net = MLP(in_features=transition_dim, out_features=2 * latent_dim, num_cells=list(hidden),
                       activation_class=nn.ReLU)

    def forward(self, context: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        out = self.net(context)
        loc, raw = out.split(self.latent_dim, dim=-1)
        return product_of_gaussians(loc, nn.functional.softplus(raw))


def make_context_encoder(transition_dim: int, latent_dim: int = 5,
                         hidden: tuple[int, ...] = (200, 200, 200), *, in_key: str = keys.CONTEXT,
                         out_keys: tuple[str, str] = (keys.Z_LOC, keys.Z_VAR)) -> TensorDictModule:
    return TensorDictModule(ContextEncoder(transition_dim, latent_dim, hidden), in_keys=[in_key],
                            out_keys=list(out_keys))
