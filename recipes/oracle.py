"""Ref+Oracle: the SAC residual over the RAG with z from the true fault, an upper bound on what
identifying the fault can buy (RMA's teacher). The fault's vector (per joint: its kind one-hot and
value) goes through a small extrinsics network, trained end to end by the critic loss; in training
the RAG follows each task's safe leg, as meta-SAC's does, and at evaluation the oracle knows the
leg too. It is not deployable: a robot does not know its fault.

    python recipes/oracle.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; the algorithm is pipeline/learn/algorithms/oracle.py.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from pipeline.learn.validation import POSITIVE, ranged
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.meta_sac import Config as MetaSACConfig


@dataclass
class Config(MetaSACConfig):
    recipe: str = "oracle"
    method: str = "Ref+Oracle"
    use_context: bool = False  # no context encoder, recognizer or Algorithm 2: the fault is known
    loss: str = "oracle"
    latent_source: str = "oracle"
    """z from the true fault's vector (pipeline/learn/agent.py AgentConfig)."""
    extrinsics_hidden: tuple[int, ...] = ranged((64, 64), POSITIVE)
    """Hidden sizes of the extrinsics network (fault vector -> z)."""


METHOD = register(Method.of(Config, color="gold", order=1.5))


if __name__ == "__main__":
    cli(Config)
