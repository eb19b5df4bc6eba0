"""Ref+FullSAC: SAC on the RAG residual without the context encoder,
trained on all 8 forward tasks (domain randomization: it sees the test tasks too).

    python recipes/full_sac.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; only the config below differs.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.meta_sac import Config as MetaSACConfig


@dataclass
class Config(MetaSACConfig):
    recipe: str = "full_sac"
    method: str = "Ref+FullSAC"
    use_context: bool = False  # no encoder or recognizer: z = 0, reference leg FL
    task_sampling: str = "random"  # each reset draws a task ...
    train_tasks: str = "all"  # ... from the train and the test tasks


METHOD = register(Method.of(Config, color="C2", order=2))


if __name__ == "__main__":
    cli(Config)
