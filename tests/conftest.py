"""Shared fixtures: one torch thread (the envs are tiny) and the Lite3 URDF when present."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch

from pipeline.world.robots import LITE3_ENV_VAR

torch.set_num_threads(1)

# CI clones the repository elsewhere with ``shared/`` beside it.
SHARED_LITE3_URDF = Path(__file__).resolve().parents[1].parent / "shared/robots/lite3/urdf/Lite3.urdf"


@pytest.fixture(scope="session")
def lite3_urdf() -> str:
    """Path to Lite3's URDF (``$LITE3_URDF`` first); skips the test when it is absent."""
    path = Path(os.environ.get(LITE3_ENV_VAR) or SHARED_LITE3_URDF)
    if not path.is_file():
        pytest.skip(f"Lite3 URDF not found at {path} (set {LITE3_ENV_VAR})")
    return str(path)
