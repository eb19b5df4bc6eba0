"""Algorithm 1's collection round, written once for every collector.

A round is two phases of ``steps_per_phase`` steps per robot. At its first step z comes from
the prior N(0, I); at the first step of the second phase, from the encoder's posterior of a
context of ``context_batch_size`` transitions drawn with replacement from the round's own
prior phase (what C_i holds then, since line 4 empties it when the round starts). Without a
context z stays 0. ``SyncRounds`` (``pipeline.learn.collection``) applies these rules
between its two phase batches in this process; ``RoundLatent`` (``pipeline.learn.workers``)
applies them step by step inside a worker's policy. ``generator`` is None for the sync loop
(torch's stream, as the reference runs drew it) and a per-worker generator in workers.
"""

from __future__ import annotations

from collections.abc import Callable

import torch


class Algorithm1Round:
    """The round's schedule and its two draws of z."""

    def __init__(self, *, latent_dim: int, steps_per_phase: int, context_batch_size: int,
                 use_context: bool = True):
        self.latent_dim, self.steps_per_phase = latent_dim, steps_per_phase
        self.context_batch_size, self.use_context = context_batch_size, use_context

    @property
    def steps(self) -> int:
        """Steps per robot and round (both phases)."""
        return 2 * self.steps_per_phase

    def starts_prior(self, step: int) -> bool:
        """Whether round step ``step`` draws z from the prior."""
        return self.use_context and step == 0

    def starts_posterior(self, step: int) -> bool:
        """Whether round step ``step`` draws z from the posterior of the prior phase."""
        return self.use_context and step == self.steps_per_phase

    def prior_z(self, robots: int, generator: torch.Generator | None = None) -> torch.Tensor:
        if not self.use_context:
            return torch.zeros(robots, self.latent_dim)
        return torch.randn(robots, self.latent_dim, generator=generator)

    def context(self, prior_phase: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """Each robot's context [robots, context_batch_size, D] from its prior-phase transitions
        [robots, steps, D]: indices drawn robot after robot, as the context buffers' sampler
        draws them task after task."""
        steps = prior_phase.shape[1]
        index = [torch.randint(0, steps, (self.context_batch_size,), generator=generator)
                 for _ in range(prior_phase.shape[0])]
        return torch.stack([rows[i] for rows, i in zip(prior_phase, index)])

    def posterior_z(self, encode: Callable[[torch.Tensor], tuple[torch.Tensor, torch.Tensor]],
                    context: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """A draw from the posterior ``encode(context)`` = (loc, var) per robot."""
        loc, var = encode(context)
        return loc + var.sqrt() * torch.randn(loc.shape, generator=generator)
