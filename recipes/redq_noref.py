"""REDQ-NoRef: REDQ over all 8 tasks without the RAG (the standing residual, as NoRef+MetaRL):
the second controlled run, since the paper does not say that its REDQ uses the RAG.

    python recipes/redq_noref.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; only the config below differs (from redq.py: the residual).
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.redq import Config as REDQConfig


@dataclass
class Config(REDQConfig):
    recipe: str = "redq_noref"
    method: str = "REDQ-NoRef"
    residual: str = "standing"  # StandingResidual: q* = q_init + a, no RAG
    residual_bound: float = 0.8  # rad, NoRef+MetaRL's bound (paper decision 15)


METHOD = register(Method.of(Config, color="darkred", order=12))


if __name__ == "__main__":
    cli(Config)
