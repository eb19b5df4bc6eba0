"""Ref+TD3: TD3 (TorchRL's TD3Loss: a deterministic actor with Gaussian exploration noise, twin
critics, delayed actor and target updates) on the RAG residual, no context encoder, trained on
the 4 training tasks (domain randomization over them, as Ref+PartSAC).

    python recipes/td3.py [--preset smoke|quick|paper] [--any-field VALUE ...]

The bill of materials is meta_sac.py's; the algorithm is pipeline/learn/algorithms/td3.py.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.evaluation.methods import Method, register
from pipeline.learn.validation import POSITIVE, UNIT, ranged
from recipes.meta_sac import PRESETS, cli, main  # noqa: F401  (every recipe has Config, PRESETS, main)
from recipes.meta_sac import Config as MetaSACConfig


@dataclass
class Config(MetaSACConfig):
    recipe: str = "td3"
    method: str = "Ref+TD3"
    use_context: bool = False  # no encoder or recognizer: z = 0, reference leg FL
    task_sampling: str = "random"  # each reset draws one of the training tasks
    loss: str = "td3"
    exploration_noise: float = ranged(0.1, UNIT)
    """Std of the Gaussian added to the actor's action while collecting, as a fraction of the
    residual's bound (TD3's 0.1 of the max action)."""
    policy_noise: float = ranged(0.2, UNIT)
    """Std of the target policy's smoothing noise, a fraction of the bound (TD3's 0.2)."""
    noise_clip: float = ranged(0.5, UNIT)
    """The smoothing noise's clip, a fraction of the bound (TD3's 0.5)."""
    policy_delay: int = ranged(2, POSITIVE)
    """Critic steps per actor and target update (TD3's 2)."""


METHOD = register(Method.of(Config, color="olive", order=4.5))


if __name__ == "__main__":
    cli(Config)
