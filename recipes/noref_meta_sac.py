"""NoRef+MetaRL: meta-SAC without the RAG, q* = q_init + a with q_init the
standing pose (section IV-B).

    python recipes/noref_meta_sac.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; only the config below differs.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.meta_sac import Config as MetaSACConfig


@dataclass
class Config(MetaSACConfig):
    recipe: str = "noref_meta_sac"
    method: str = "NoRef+MetaRL"
    residual: str = "standing"  # StandingResidual instead of RAGResidual
    residual_bound: float = 0.8
    """rad. The policy makes the whole gait, so far wider than the method's 0.15 (chosen
    before any run, from the A1 trot's joint ranges, about +-0.5 rad around standing)."""


METHOD = register(Method.of(Config, color="C5", order=5))


if __name__ == "__main__":
    cli(Config)
