"""The online selection module (``pipeline.world.online_selection``) as an episode controller.

Where ``Adaptive`` (Algorithm 2) reads one context at the start and fixes z and the reference
leg, ``OnlineAdaptive`` keeps a rolling context per robot and re-reads it every few steps, so
a fault that strikes mid-episode (``EnvConfig.onset_seconds``) is found. Before the first full
window z is the prior's mean (0) and the reference leg FL, as in Algorithm 2's first phase.
"""

from __future__ import annotations

import torch

from pipeline.envs.stack import find_rag
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.agent import Agent
from pipeline.learn.buffers import context_vector
from pipeline.world.online_selection import OnlineSelection, OnlineSelectionConfig


class OnlineAdaptive(Adaptive):
    """A controller for ``pipeline.evaluation.episodes.run_episodes``: the learned policy with
    the online selection module (Algorithm 2's ``act``, its own context and decisions)."""

    name = "ref+metarl-online"

    def __init__(self, agent: Agent, *, config: OnlineSelectionConfig = OnlineSelectionConfig(),
                 true_legs: list[str] | None = None):
        super().__init__(agent, true_legs=true_legs)
        self.config = config

    def reset(self, env) -> None:
        self.rag = find_rag(env)
        if self.rag is None:
            raise ValueError("the online selection module switches the RAG's reference leg; "
                             "this env has no RAG")
        n = env.batch_size.numel()
        for i in range(n):
            self.rag.set_reference_leg("FL", index=i)
        self.z = torch.zeros(n, self.agent.config.latent_dim)
        self.modules = [OnlineSelection(self.config, reference_leg="FL") for _ in range(n)]
        self.step = 0

    @torch.no_grad()
    def observe(self, td, env) -> None:
        self.step += 1
        transitions = context_vector(td).numpy()
        due = [i for i, module in enumerate(self.modules) if module.push(transitions[i])]
        if not due:
            return
        contexts = torch.stack([torch.from_numpy(self.modules[i].context()) for i in due])
        loc, _ = self.agent.posterior(contexts)
        probs = torch.softmax(self.agent.recognizer(loc), -1).numpy()
        for row, i in enumerate(due):
            self.z[i] = loc[row]
            leg = self.modules[i].read(self.step, probs[row])
            if leg != self.rag.reference_legs[i]:
                self.rag.set_reference_leg(leg, index=i)

    def summary(self) -> list[dict]:
        return [{**module.summary(), "true_leg": self.true_legs[i] if self.true_legs else None}
                for i, module in enumerate(self.modules)]
