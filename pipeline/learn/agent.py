"""The meta-SAC agent: every network of the method, built from one config."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from modules import ContextEncoder, Extrinsics, Recognizer, make_actor, make_qvalue, make_value
from modules.actor import DeterministicActor
from pipeline.learn.buffers import transition_dim
from pipeline.world import keys
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND
from pipeline.world.faults import fault_vector_dim
from pipeline.world.robots import LEGS


@dataclass(frozen=True)
class AgentConfig:
    latent_dim: int = 5
    """Size of the task latent z (the paper does not give it; PEARL uses 5)."""
    encoder_hidden: tuple[int, ...] = (200, 200, 200)
    encoder_inputs: str = "raw"
    """raw or normalized_delta (modules/context_encoder.py ``ENCODER_INPUTS``)."""
    recognizer_hidden: tuple[int, ...] = (200, 200, 200)
    actor_hidden: tuple[int, ...] = (300, 300, 300)
    critic_hidden: tuple[int, ...] = (300, 300, 300)
    residual_bound: float = DEFAULT_RESIDUAL_BOUND
    """Largest joint residual the actor may add to the RAG (rad)."""
    latent_source: str = "context"
    """Where z comes from: context (the encoder's posterior, or 0 without a context) or oracle
    (the extrinsics network of the true fault's vector: Ref+Oracle, an upper bound)."""
    extrinsics_hidden: tuple[int, ...] = (64, 64)
    """The oracle's extrinsics network (latent_source oracle)."""


class Agent(nn.Module):
    """Actor, twin Q (one module, twinned by the loss), V, context encoder and recognizer."""

    def __init__(self, config: AgentConfig = AgentConfig(), obs_dim: int = keys.STATE_DIM,
                 action_dim: int = 12):
        super().__init__()
        self.config = config
        z = config.latent_dim
        self.actor = make_actor(obs_dim, z, action_dim, config.residual_bound, config.actor_hidden)
        self.qvalue = make_qvalue(obs_dim, action_dim, z, config.critic_hidden)
        self.value = make_value(obs_dim, z, config.critic_hidden)
        delta = config.encoder_inputs == "normalized_delta"
        self.encoder = ContextEncoder(transition_dim(obs_dim, action_dim), z, config.encoder_hidden,
                                      state_dim=obs_dim if delta else None)
        self.recognizer = Recognizer(z, config.recognizer_hidden)
        # Built last, and only for the oracle: every other run draws its weights as before.
        self.extrinsics = (Extrinsics(fault_vector_dim(), z, config.extrinsics_hidden)
                           if config.latent_source == "oracle" else None)

    def deterministic_actor(self) -> DeterministicActor:
        return DeterministicActor(self.actor.module[0].module, self.config.residual_bound)

    @torch.no_grad()
    def posterior(self, context: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """z's posterior (loc, var) from a context (N, transition_dim); the prior when N = 0."""
        if context.shape[-2] == 0:
            shape = (*context.shape[:-2], self.config.latent_dim)
            return torch.zeros(shape), torch.ones(shape)
        return self.encoder(context)

    @torch.no_grad()
    def injured_leg(self, z: torch.Tensor) -> str:
        return LEGS[int(self.recognizer(z).argmax(-1))]

