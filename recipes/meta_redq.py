"""Ref+MetaREDQ (beyond the paper): meta-SAC's context encoder, recognizer and adaptation
with REDQ's critic ensemble (10 Q nets, V's target the minimum of a random 2, the actor on
their mean), trained on the 4 training tasks only.

    python recipes/meta_redq.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; only the config below differs.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.meta_sac import Config as MetaSACConfig


@dataclass
class Config(MetaSACConfig):
    recipe: str = "meta_redq"
    method: str = "Ref+MetaREDQ"
    critic: str = "ensemble_v"  # pipeline.learn.meta_sac._EnsembleSACLoss inside MetaSACLoss, with V
    num_critics: int = 10  # REDQ's ensemble
    critic_subset: int = 2  # REDQ's in-target minimisation set


METHOD = register(Method.of(Config, color="darkviolet", order=13))


if __name__ == "__main__":
    cli(Config)
