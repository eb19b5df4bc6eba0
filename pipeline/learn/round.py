"""Algorithm 1's collection round, written once for every collector.

A round is two phases of ``steps_per_phase`` steps per robot. At its first step z comes from
the prior N(0, I); at the first step of the second phase, from the encoder's posterior of a
context of ``context_batch_size`` transitions drawn with replacement from the round's own
prior phase (what C_i holds then, since line 4 empties it when the round starts). Without a
context z stays 0. ``SyncRounds`` (``pipeline.learn.collection``) applies these rules
between its two phase batches in this process; ``RoundLatent`` (``pipeline.learn.workers``)
applies them step by step inside a worker's policy. ``generator`` is None for the sync loop
(torch's stream, as the reference runs drew it) and a per-worker generator in workers.

Two variants, for the encoder issue's controlled runs (``results/encoder/README.md``):

- ``latent_draw`` ``step`` reads Algorithm 1's line 7 literally: at every step t > 0, z is a
  fresh draw from the posterior of a context drawn from the round's transitions before t (C_i
  so far); at t = 0, when C_i is empty, from the prior. Only the worker collectors run it: their
  policy runs step by step, the single-process loop's phase by phase.
- ``context_phases`` ``prior`` keeps only the prior phase in C_i (PEARL's encoder buffer keeps
  only the data collected with z from the prior), so the critic's z and the step draws read
  contexts of the prior phase; the posterior phase goes to B_i alone.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

LATENT_DRAWS = ("phase", "step")
"""When z is drawn: once per phase (PEARL's collection, the default) or at every step (Algorithm 1)."""
CONTEXT_PHASES = ("both", "prior")
"""What C_i keeps of a round: both phases (the default) or the prior phase only (PEARL)."""


class Algorithm1Round:
    """The round's schedule and its draws of z."""

    def __init__(self, *, latent_dim: int, steps_per_phase: int, context_batch_size: int,
                 use_context: bool = True, latent_draw: str = "phase", context_phases: str = "both"):
        if latent_draw not in LATENT_DRAWS or context_phases not in CONTEXT_PHASES:
            raise ValueError(f"latent_draw {latent_draw!r} / context_phases {context_phases!r}; valid: "
                             f"{', '.join(LATENT_DRAWS)} / {', '.join(CONTEXT_PHASES)}")
        self.latent_dim, self.steps_per_phase = latent_dim, steps_per_phase
        self.context_batch_size, self.use_context = context_batch_size, use_context
        self.latent_draw, self.context_phases = latent_draw, context_phases

    @property
    def context_keeps_posterior(self) -> bool:
        """Whether C_i keeps the posterior phase's transitions too."""
        return self.context_phases == "both"

    @property
    def steps(self) -> int:
        """Steps per robot and round (both phases)."""
        return 2 * self.steps_per_phase

    def starts_prior(self, step: int) -> bool:
        """Whether round step ``step`` draws z from the prior."""
        return self.use_context and step == 0

    def starts_posterior(self, step: int) -> bool:
        """Whether round step ``step`` draws z from the posterior: of the prior phase at the
        second phase's first step, or (``latent_draw`` step) of C_i so far at every step > 0."""
        if self.latent_draw == "step":
            return self.use_context and 0 < step < self.steps
        return self.use_context and step == self.steps_per_phase

    def context_steps(self, step: int) -> int:
        """How many of the round's first transitions the posterior at ``step`` draws from:
        those C_i holds then."""
        if self.latent_draw == "phase":
            return self.steps_per_phase
        return step if self.context_keeps_posterior else min(step, self.steps_per_phase)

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
