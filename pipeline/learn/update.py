"""One gradient step of any registered loss (objective, backward, Adam, target update), and the
optimizer every loss trains with.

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


def make_optimizer(loss: torch.nn.Module, actor: torch.nn.Module, *, lr: float,
                   actor_lr: float, adam: str = "default") -> torch.optim.Adam:
    """One Adam over every loss parameter: the actor's at ``actor_lr``, the rest at ``lr``;
    ``adam`` picks the implementation (``ADAM_KINDS``)."""
    actor_ids = {id(p) for p in actor.parameters()}
    return torch.optim.Adam([
        {"params": [p for p in loss.parameters() if id(p) in actor_ids], "lr": actor_lr},
        {"params": [p for p in loss.parameters() if id(p) not in actor_ids], "lr": lr}],
        foreach=True if adam == "foreach" else None, fused=True if adam == "fused" else None)


def make_update_step(loss: torch.nn.Module, optimizer: torch.optim.Optimizer, target_updater, *,
                     compile: bool = False, precision: str = "fp32") -> Callable[..., TensorDictBase]:
    """``step(batch, context, legs, actor=True, targets=True, **extra) -> losses``; ``actor=False``
    leaves the actor's terms out (the critic warm-up, TD3's delayed steps), ``targets=False`` the
    target nets where they are; ``extra`` goes to the loss (meta-SAC's ``recognizer_context``)."""

    def objective(batch, context, legs, actor: bool, extra: dict):
        with autocast(precision):
            losses = loss(batch, context, legs, **extra)
        return total_loss(losses, actor=actor), losses

    forward = torch.compile(objective) if compile else objective

    def step(batch: TensorDictBase, context: torch.Tensor, legs: torch.Tensor, actor: bool = True,
             targets: bool = True, **extra):
        total, losses = forward(batch, context, legs, actor, extra)
        optimizer.zero_grad()
        total.backward()
        with record_function("optimizer"):
            optimizer.step()
        if targets:
            with record_function("target_nets"):
                target_updater.step()
        return losses

    return step
