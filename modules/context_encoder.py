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

from modules.fp32_output import keep_output_fp32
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


ENCODER_INPUTS = ("raw", "normalized_delta")
"""What each transition's Gaussian is computed from: raw (s, a, r, s'), as PEARL and the paper
feed it; normalized_delta ((s, a, r, s') and s' - s, each feature standardized with statistics
fixed once from the warm-up data). A stuck joint's signature is a change of its angle near 0
while the others trot; s' - s states it directly, and standardizing keeps the joint velocities
(tens of rad/s) from drowning it (results/encoder/README.md, decision 6)."""


class ContextEncoder(nn.Module):
    """Plain core: ``context`` (..., N, transition_dim) -> posterior ``(loc, var)`` (..., latent).

    ``state_dim`` given (``normalized_delta``): the transition's s' - s is appended, and every
    feature is shifted and scaled by buffers that ``fit_normalization`` sets (identity until
    then); the buffers travel with the weights, into checkpoints and the ONNX graph.
    """

    def __init__(self, transition_dim: int, latent_dim: int = 5,
                 hidden: tuple[int, ...] = (200, 200, 200), *, state_dim: int | None = None):
        super().__init__()
        self.latent_dim, self.state_dim = latent_dim, state_dim
        features = transition_dim + (state_dim or 0)
        if state_dim is not None:
            self.register_buffer("input_shift", torch.zeros(features))
            self.register_buffer("input_scale", torch.ones(features))
            self.register_buffer("normalization_fitted", torch.zeros((), dtype=torch.bool))
        self.net = keep_output_fp32(MLP(in_features=features, out_features=2 * latent_dim,
                                        num_cells=list(hidden), activation_class=nn.ReLU))

    def _with_delta(self, context: torch.Tensor) -> torch.Tensor:
        d = self.state_dim
        return torch.cat([context, context[..., -d:] - context[..., :d]], -1)  # layout (s, a, r, s')

    def features(self, context: torch.Tensor) -> torch.Tensor:
        if self.state_dim is None:
            return context
        return (self._with_delta(context) - self.input_shift) / self.input_scale

    @torch.no_grad()
    def fit_normalization(self, transitions: torch.Tensor, *, min_scale: float = 0.0) -> None:
        """Fix the feature statistics from ``transitions`` [N, transition_dim] (once, after the
        warm-up); a feature that never varies keeps scale 1, and no scale is below ``min_scale``
        (a feature that barely varies in a small sample would multiply its rounding by 1/std)."""
        if self.state_dim is None:
            raise ValueError("fit_normalization needs the normalized_delta inputs (state_dim)")
        raw = self._with_delta(transitions)
        std = raw.std(0)
        self.input_shift.copy_(raw.mean(0))
        self.input_scale.copy_(torch.where(std > 1e-6, std.clamp(min=min_scale), torch.ones_like(std)))
        self.normalization_fitted.fill_(True)

    def forward(self, context: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        out = self.net(self.features(context))
        loc, raw = out.split(self.latent_dim, dim=-1)
        return product_of_gaussians(loc, nn.functional.softplus(raw))

    def posteriors(self, contexts: list[torch.Tensor]) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """``forward`` of each context (of any batch shape and length) in one pass of the network:
        the same numbers within float rounding, one larger matrix product per layer."""
        if len(contexts) == 1:
            return [self(contexts[0])]
        rows = [c.reshape(-1, c.shape[-1]) for c in contexts]
        out = self.net(self.features(torch.cat(rows)))
        posteriors = []
        for c, part in zip(contexts, out.split([len(r) for r in rows])):
            loc, raw = part.reshape(*c.shape[:-1], -1).split(self.latent_dim, dim=-1)
            posteriors.append(product_of_gaussians(loc, nn.functional.softplus(raw)))
        return posteriors


def make_context_encoder(transition_dim: int, latent_dim: int = 5,
                         hidden: tuple[int, ...] = (200, 200, 200), *, in_key: str = keys.CONTEXT,
                         out_keys: tuple[str, str] = (keys.Z_LOC, keys.Z_VAR)) -> TensorDictModule:
    return TensorDictModule(ContextEncoder(transition_dim, latent_dim, hidden), in_keys=[in_key],
                            out_keys=list(out_keys))
