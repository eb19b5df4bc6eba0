"""Foothold+MetaRL: meta-SAC correcting the RAG's foot targets in Cartesian
space, q* = IK(p_ref + a) (section IV-B).

    python recipes/foothold_meta_sac.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; only the config below differs.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.meta_sac import Config as MetaSACConfig


@dataclass
class Config(MetaSACConfig):
    recipe: str = "foothold_meta_sac"
    method: str = "Foothold+MetaRL"
    residual: str = "foothold"  # FootholdResidual instead of RAGResidual
    residual_bound: float = 0.04
    """m per foot axis: about what the method's 0.15 rad moves a foot on a 0.2 m link
    (chosen before any run)."""


METHOD = register(Method.of(Config, color="C6", order=6))


if __name__ == "__main__":
    cli(Config)
