"""The files a rollout writes (``rollout.npz``, ``metrics.json``, ``rollout.png``); torch-free,
so the deploy loop writes the same files as ``pipeline.rollout``."""

from __future__ import annotations

import json
import os
import tempfile

import numpy as np

from pipeline.evaluation.plots import plot_rollout

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def project_relative(path: str) -> str:
    """``path`` relative to the project root when it lies inside it (results carry no
    machine's absolute paths), else as given."""
    rel = os.path.relpath(os.path.abspath(path), ROOT)
    return path if rel.startswith("..") else rel


def write_outputs(out: str, data: dict, metrics: dict, title: str) -> None:
    os.makedirs(out, exist_ok=True)
    targets = {"rollout.npz": None, "metrics.json": None, "rollout.png": None}
    for name in targets:
        fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{name}.", suffix=os.path.splitext(name)[1])
        os.close(fd)
        targets[name] = tmp
    np.savez_compressed(targets["rollout.npz"], **data)
    with open(targets["metrics.json"], "w") as f:
        json.dump(metrics, f, indent=2)
    plot_rollout(data, title, targets["rollout.png"])
    for name, tmp in targets.items():
        os.replace(tmp, os.path.join(out, name))
