"""Sensor noise of Table III, torch-free: the transform and the deploy loop share it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from pipeline.world import keys

# Table III: zero-mean Gaussian noise, standard deviation per state part. The paper
# lists none for the foot contacts, so they stay exact.
TABLE_III_STD = {
    keys.BASE_LIN_VEL: 0.1,
    keys.BASE_RPY: 0.1,
    keys.BASE_ANG_VEL: 0.5,
    keys.JOINT_POS: 0.01,
    keys.JOINT_VEL: 1.0,
    keys.FOOT_CONTACT: 0.0,
}


def std_vector(std: Mapping[str, float] = TABLE_III_STD,
               layout: Sequence[tuple[str, int]] = keys.STATE_LAYOUT) -> np.ndarray:
    """Per-entry standard deviation over the flat state, in ``layout`` order."""
    return np.concatenate([np.full(n, float(std.get(k, 0.0))) for k, n in layout])
