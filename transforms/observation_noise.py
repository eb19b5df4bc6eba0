"""ObservationNoise: Table III noise on the actor's copy of the state only."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite
from torchrl.envs import Transform

from pipeline.world import keys
from pipeline.world.noise import TABLE_III_STD, std_vector


class ObservationNoise(Transform):
    """Writes ``out_key`` = ``in_key`` + N(0, std) with std set per named state part.

    The clean ``in_key`` is left untouched, so the critic reads it while the actor
    reads the noisy copy (asymmetric noise, section IV-A1).
    """

    def __init__(self, in_keys: Sequence[str] = (keys.OBSERVATION,),
                 out_keys: Sequence[str] = (keys.OBSERVATION_ACTOR,), *,
                 std: Mapping[str, float] = TABLE_III_STD,
                 layout: Sequence[tuple[str, int]] = keys.STATE_LAYOUT, seed: int | None = None):
        super().__init__(in_keys=list(in_keys), out_keys=list(out_keys))
        unknown = set(std) - {k for k, _ in layout}
        if unknown:
            raise ValueError(f"noise for unknown state parts {sorted(unknown)}; "
                             f"valid choices: {', '.join(k for k, _ in layout)}")
        self.register_buffer("std", torch.as_tensor(std_vector(std, layout), dtype=torch.float32))
        self.generator = torch.Generator()
        self.generator.manual_seed(seed if seed is not None else torch.seed())

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        noise = torch.randn(obs.shape, generator=self.generator, dtype=obs.dtype)
        return obs + noise * self.std

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        for in_key, out_key in zip(self.in_keys, self.out_keys):
            observation_spec[out_key] = observation_spec[in_key].clone()
        return observation_spec
