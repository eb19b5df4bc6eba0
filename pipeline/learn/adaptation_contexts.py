"""Contexts collected as Algorithm 2 collects them, kept for the recognizer's cross-entropy.

The context buffers C_i hold mid-episode transitions of a training round (z from the prior
or the posterior, stochastic actions, each task's safe reference leg). Algorithm 2 shows the
encoder and recognizer something else: the first ``adapt_steps`` steps of an episode from
standing, with z = 0, the mean action and reference leg FL. With ``recognizer_contexts
adaptation`` the recipe collects such contexts in fresh simulators every few rounds (the
evaluation layer's ``held_out_contexts``, with training seeds) and eq. (17) trains on them.
This store keeps the newest ``capacity`` per task (all with None) and samples them, each
sampled context a random subset of half to all of its transitions: the product of Gaussians
reads any number, and the subsets multiply the distinct contexts the recognizer sees (with 32
stored per task it learned them by heart).
"""

from __future__ import annotations

import torch

from pipeline.world.robots import LEGS

ADAPTATION_SEED = 50_000
"""First seed of these training contexts: apart from the diagnostics' (20,000 on) and Fig. 10's."""


class AdaptationContexts:
    """Per task, the newest ``capacity`` contexts [adapt_steps, transition_dim] and their leg."""

    def __init__(self, num_tasks: int, capacity: int | None = None):
        self.capacity = capacity
        self.contexts: list[list[torch.Tensor]] = [[] for _ in range(num_tasks)]
        self.legs: list[int] = [0] * num_tasks

    def add(self, task: int, contexts: torch.Tensor, leg: str) -> None:
        kept = self.contexts[task] + list(contexts)
        self.contexts[task] = kept if self.capacity is None else kept[-self.capacity:]
        self.legs[task] = LEGS.index(leg)

    def __len__(self) -> int:
        return sum(len(c) for c in self.contexts)

    def state_dict(self) -> dict:
        """For checkpoints: a resumed run trains on the contexts it had collected."""
        return {"contexts": [torch.stack(c) if c else None for c in self.contexts], "legs": list(self.legs)}

    def load_state_dict(self, state: dict) -> None:
        self.contexts = [list(c) if c is not None else [] for c in state["contexts"]]
        self.legs = list(state["legs"])

    def sample(self, per_task: int,
               generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """``per_task`` contexts of every task that has some: ([N, n, D], legs [N]), each of ``n``
        of its ``steps`` transitions drawn without replacement, n in [steps / 2, steps]."""
        picked, legs = [], []
        for task, stored in enumerate(self.contexts):
            if not stored:
                continue
            index = torch.randint(len(stored), (per_task,), generator=generator)
            picked += [stored[int(i)] for i in index]
            legs += [self.legs[task]] * per_task
        contexts = torch.stack(picked)
        steps = contexts.shape[1]
        n = int(torch.randint((steps + 1) // 2, steps + 1, (), generator=generator))
        order = torch.rand(contexts.shape[:2], generator=generator).argsort(1)[:, :n]
        subset = torch.gather(contexts, 1, order[..., None].expand(-1, -1, contexts.shape[-1]))
        return subset, torch.tensor(legs)
