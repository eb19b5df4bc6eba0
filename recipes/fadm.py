"""FADM: an ensemble dynamics model with damage and future-trajectory information, and CEM
(section IV-C, ref. [12]).

    python recipes/fadm.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is grbal.py's; only the config below differs. The damage information
is observed, never given: each joint's command-tracking error and speed over the robot's
last M transitions (``pipeline.learn.mbrl.learners.damage_features``).
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.grbal import PRESETS as GRBAL_PRESETS
from recipes.grbal import Config as GrBALConfig
from recipes.grbal import cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)


@dataclass
class Config(GrBALConfig):
    recipe: str = "fadm"
    method: str = "FADM"
    learner: str = "fadm"
    members: int = 3  # the ensemble
    rollout_weight: float = 1.0  # the future-trajectory term
    candidates: int = 64  # CEM: 3 iterations of 64 sequences, the 8 best refit the Gaussian
    plan_iterations: int = 3
    top_k: int = 8


METHOD = register(Method.of(Config, color="C8", order=8))


PRESETS = {**GRBAL_PRESETS,
           "smoke": {**GRBAL_PRESETS["smoke"], "members": 2, "plan_iterations": 2, "top_k": 4},
           "paper": {**GRBAL_PRESETS["paper"], "members": 5, "candidates": 500, "plan_iterations": 5,
                     "top_k": 50}}


if __name__ == "__main__":
    cli(Config, PRESETS)
