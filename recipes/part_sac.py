"""Ref+PartSAC: SAC on the RAG residual without the context encoder,
trained on the 4 training tasks (domain randomization over them).

    python recipes/part_sac.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; only the config below differs.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.meta_sac import Config as MetaSACConfig


@dataclass
class Config(MetaSACConfig):
    recipe: str = "part_sac"
    method: str = "Ref+PartSAC"
    use_context: bool = False  # no encoder or recognizer: z = 0, reference leg FL
    task_sampling: str = "random"  # each reset draws one of the training tasks


METHOD = register(Method.of(Config, color="C3", order=3))


if __name__ == "__main__":
    cli(Config)
