"""REDQ-train: REDQ (TorchRL's REDQLoss, 10 critics) on the 4 training tasks only, the same
data as Ref+MetaRL: the first controlled run of why REDQ beats the method here.

    python recipes/redq_train_tasks.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; only the config below differs (from redq.py: the tasks).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pipeline.evaluation.methods import Method, register  # noqa: E402
from recipes.meta_sac import PRESETS, cli, main  # noqa: E402,F401  (every recipe has Config, PRESETS, main)
from recipes.redq import Config as REDQConfig  # noqa: E402


@dataclass
class Config(REDQConfig):
    recipe: str = "redq_train_tasks"
    method: str = "REDQ-train"
    train_tasks: str = "train"  # never a test task


METHOD = register(Method.of(Config, color="lightcoral", order=11))


if __name__ == "__main__":
    cli(Config)
