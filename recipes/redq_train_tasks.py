"""REDQ-train: REDQ (TorchRL's REDQLoss, 10 critics) on the 4 training tasks only, the same
data as Ref+MetaRL: the first controlled run of why REDQ beats the method here.

    python recipes/redq_train_tasks.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; only the config below differs (from redq.py: the tasks).
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.redq import Config as REDQConfig


@dataclass
class Config(REDQConfig):
    recipe: str = "redq_train_tasks"
    method: str = "REDQ-train"
    train_tasks: str = "train"  # never a test task


METHOD = register(Method.of(Config, color="lightcoral", order=11))


if __name__ == "__main__":
    cli(Config)
