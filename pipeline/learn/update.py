"""One gradient step of any registered loss: objective, backward, Adam, target update.

``compile=True`` runs the objective (the loss modules' forward and the sum of its terms)
through ``torch.compile``; backward and Adam stay eager. ``precision`` bf16 runs that forward
under CPU bf16 autocast (``pipeline.learn.precision``). ``python -m pipeline.bench update``
measures each on this machine; the recipes default to the faster one where learning holds.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from tensordict import TensorDictBase
from torch.profiler import record_function

from pipeline.learn.meta_sac import total_loss
from pipeline.learn.precision import autocast

ADAM_KINDS = ("default", "foreach", "fused")
"""torch.optim.Adam's implementations: its own choice (a loop over tensors on CPU; what the
committed results before the throughput work used), multi-tensor (foreach) or one fused kernel."""


def make_update_step(loss: torch.nn.Module, optimizer: torch.optim.Optimizer, target_updater, *,
                     compile: bool = False, precision: str = "fp32") -> Callable[..., TensorDictBase]:
    """``step(batch, context, legs, actor=True, **extra) -> losses``; ``actor=False`` is the critic
    warm-up; ``extra`` goes to the loss (meta-SAC's ``recognizer_context`` and ``recognizer_legs``)."""

    def objective(batch, context, legs, actor: bool, extra: dict):
        with autocast(precision):
            losses = loss(batch, context, legs, **extra)
        return total_loss(losses, actor=actor), losses

    forward = torch.compile(objective) if compile else objective

    def step(batch: TensorDictBase, context: torch.Tensor, legs: torch.Tensor, actor: bool = True, **extra):
        total, losses = forward(batch, context, legs, actor, extra)
        optimizer.zero_grad()
        total.backward()
        with record_function("optimizer"):
            optimizer.step()
        with record_function("target_nets"):
            target_updater.step()
        return losses

    return step
