"""REDQ: TorchRL's REDQLoss (10 critics, a random 2 in each target) on the RAG
residual, no context encoder, domain randomization over all 8 forward tasks.

    python recipes/redq.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; only the config below differs.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.meta_sac import Config as MetaSACConfig


@dataclass
class Config(MetaSACConfig):
    recipe: str = "redq"
    method: str = "REDQ"
    use_context: bool = False  # no encoder or recognizer: z = 0, reference leg FL
    task_sampling: str = "random"
    train_tasks: str = "all"
    loss: str = "redq"  # the swap against full_sac.py, with its ensemble size below
    num_critics: int = 10  # REDQ's ensemble (its paper's setting)
    critic_subset: int = 2  # REDQ's in-target minimisation set


METHOD = register(Method.of(Config, color="C4", order=4))


if __name__ == "__main__":
    cli(Config)
