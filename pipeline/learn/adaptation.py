"""Algorithm 2: adapt to an unknown stuck joint from a short context, then act with the posterior z.

Decisions: before adaptation z is the prior's mean (0), not a fresh sample per step,
so an evaluation is reproducible; after it, z is the posterior mean. The actor acts
deterministically (``bound * tanh(loc)``) in both phases. The context is built from
the actor's noisy observations, as in training.
"""

from __future__ import annotations

import numpy as np
import torch

from pipeline.envs.stack import find_rag, find_transform
from pipeline.learn.agent import Agent
from pipeline.learn.buffers import context_vector
from pipeline.world import keys
from pipeline.world.faults import reference_leg_avoiding
from transforms import FaultInjection


class Adaptive:
    """A controller for ``pipeline.evaluation.episodes.run_episodes``: Ref+MetaRL with online adaptation."""

    name = "ref+metarl"

    def __init__(self, agent: Agent, *, adapt_steps: int = 50, true_legs: list[str] | None = None,
                 switch_reference: bool = True, use_context: bool = True):
        """``use_context=False``: a policy without encoder (the SAC baselines): z stays 0
        and the reference leg stays FL. Without a RAG (NoRef) nothing is switched."""
        self.agent, self.adapt_steps = agent, adapt_steps
        self.true_legs, self.switch_reference = true_legs, switch_reference
        self.use_context = use_context
        self.actor = agent.deterministic_actor()

    def reset(self, env) -> None:
        self.rag = find_rag(env)  # None without a RAG (NoRef): nothing to switch
        n = env.batch_size.numel()
        for i in range(n if self.rag is not None else 0):
            self.rag.set_reference_leg("FL", index=i)  # Algorithm 2, line 2
        self.z = torch.zeros(n, self.agent.config.latent_dim)
        self.z_var = torch.ones(n, self.agent.config.latent_dim)  # the prior's, until adaptation
        self.context: list[torch.Tensor] = []
        self.predicted: list[str] | None = None
        if self.agent.extrinsics is not None:
            self._from_true_fault(env)

    @torch.no_grad()
    def _from_true_fault(self, env) -> None:
        """The oracle (Ref+Oracle): z from each robot's true fault, and the RAG on a leg that
        avoids the fault's legs (unless ``switch_reference`` is off: then it stays FL)."""
        injection, n = find_transform(env, FaultInjection), env.batch_size.numel()
        # Before the env's first reset its faults are the fixed ones the evaluation gave it.
        faults = (injection.faults if len(injection.faults) == n
                  else [injection.sample(i)[0] for i in range(n)])
        self.z = self.agent.extrinsics(torch.from_numpy(np.stack([f.vector() for f in faults])))
        if self.switch_reference and self.rag is not None:
            for i, fault in enumerate(faults):
                self.rag.set_reference_leg(reference_leg_avoiding([j.split("_")[0] for j in fault.joints]),
                                           index=i)

    @torch.no_grad()
    def act(self, td):
        td.set(keys.Z, self.z)
        return td.set(keys.ACTION, self.actor(td[keys.OBSERVATION_ACTOR], self.z))

    @torch.no_grad()
    def observe(self, td, env) -> None:
        if self.predicted is not None or not self.use_context:
            return
        self.context.append(context_vector(td))
        if len(self.context) < self.adapt_steps:
            return
        context = torch.stack(self.context, -2)  # [robots, steps, transition]
        loc, self.z_var = self.agent.posterior(context)
        self._adapted(loc)

    def _adapted(self, loc: torch.Tensor) -> None:
        """Algorithm 2 once the context is full: act with the posterior mean, name the injured
        leg and switch the RAG to a leg that avoids it (the diagnostics' ablations override it)."""
        self.z = loc
        self.predicted = [self.agent.injured_leg(z) for z in loc]
        if self.switch_reference and self.rag is not None:
            for i, leg in enumerate(self.predicted):
                self.rag.set_reference_leg(reference_leg_avoiding([leg]), index=i)

    def summary(self) -> list[dict]:
        n = len(self.z)
        legs = self.rag.reference_legs if self.rag is not None else [None] * n
        if not self.use_context:
            return [{"reference_leg": leg} for leg in legs]
        out = []
        for i, ref in enumerate(legs):
            out.append({
                "adapt_steps": self.adapt_steps,
                "predicted_leg": self.predicted[i] if self.predicted else None,
                "true_leg": self.true_legs[i] if self.true_legs else None,
                "reference_leg": ref,
            })
        return out
