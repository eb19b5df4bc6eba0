"""The output layer that stays float32 when the learner runs under bf16 autocast.

bf16 keeps 8 bits of mantissa: a Q value near 60 (a reward of about 0.6 per step over a
horizon of 100) is then stored to +-0.25, more than the TD errors the critic learns from, and
a pre-tanh mean or a log-variance loses its small differences the same way. So every network's
last layer runs in float32 on its float32 cast input, while the hidden layers, where the
arithmetic is, run in bf16 (``pipeline.learn.precision``). Outside autocast the layer is
``nn.Linear`` exactly: same parameters, same state_dict keys, same ONNX graph.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional


class Float32Linear(nn.Linear):
    """``nn.Linear`` whose product runs in float32 even inside a CPU autocast region."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if torch.is_autocast_enabled("cpu"):
            with torch.autocast("cpu", enabled=False):
                return functional.linear(x.float(), self.weight, self.bias)
        return super().forward(x)


def keep_output_fp32(mlp: nn.Sequential) -> nn.Sequential:
    """Make ``mlp``'s last layer a ``Float32Linear`` in place (its parameters untouched)."""
    last = mlp[-1]
    if not isinstance(last, nn.Linear):
        raise TypeError(f"the last layer of {type(mlp).__name__} is {type(last).__name__}, not nn.Linear")
    last.__class__ = Float32Linear  # a class swap, not a new layer: the weights and their keys stay
    return mlp
