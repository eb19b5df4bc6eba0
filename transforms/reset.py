"""The one helper transforms share with the env: which robots a reset call targets."""

from __future__ import annotations

import numpy as np
from tensordict import TensorDictBase


def reset_mask(tensordict: TensorDictBase | None, n: int) -> np.ndarray:
    """Which of ``n`` robots a reset call targets (all when no ``_reset`` entry is given)."""
    if tensordict is None or "_reset" not in tensordict.keys():
        return np.ones(n, dtype=bool)
    return tensordict.get("_reset").reshape(n).numpy().astype(bool)
