"""ReBAL: a recurrent dynamics model that learns its own update rule from the last M
transitions, with MPC (section IV-C, ref. [11]).

    python recipes/rebal.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is grbal.py's; only the config below differs.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.grbal import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.grbal import Config as GrBALConfig


@dataclass
class Config(GrBALConfig):
    recipe: str = "rebal"
    method: str = "ReBAL"
    learner: str = "rebal"  # a GRU over the last M transitions conditions the MLP


METHOD = register(Method.of(Config, color="saddlebrown", order=10))


if __name__ == "__main__":
    cli(Config)
