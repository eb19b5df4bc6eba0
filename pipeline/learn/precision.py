"""The learner's arithmetic precision: float32 or bf16 autocast (``--precision``).

bf16 runs the loss's forward under CPU autocast: the matrix products of the hidden layers in
bf16 (about 5x float32's GEMM rate on a CPU with AVX-512 BF16), every network's output layer
in float32 (``modules.fp32_output``), and the parameters, their gradients and Adam's state in
float32 throughout (autocast casts a weight for the product; its gradient flows back to the
float32 parameter). Backward runs outside the region, in the dtypes the forward chose, as
torch's autocast guide prescribes. ``python -m pipeline.bench update`` measures both.
"""

from __future__ import annotations

import contextlib

import torch

PRECISIONS = ("fp32", "bf16")
"""fp32: plain float32; bf16: the forward under CPU bf16 autocast, outputs and state float32."""


def autocast(precision: str):
    """The context the loss's forward runs in for ``precision`` (one of ``PRECISIONS``)."""
    if precision not in PRECISIONS:
        raise ValueError(f"unknown precision {precision!r}; valid: {', '.join(PRECISIONS)}")
    if precision == "fp32":
        return contextlib.nullcontext()
    return torch.autocast("cpu", dtype=torch.bfloat16)
