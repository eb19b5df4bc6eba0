"""What every recipe's ``main`` does first: its run's name, its folder with ``config.json``,
and the learner's torch threads. One home, so the recipes' run folders look alike."""

from __future__ import annotations

import dataclasses
import json
import os
import time
from dataclasses import dataclass
from typing import ClassVar

from pipeline.learn.checkpoint import CHECKPOINT_FORMAT
from pipeline.learn.validation import NON_NEGATIVE, POSITIVE, ranged
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND


def run_name(cfg, robot_name: str, state: dict | None = None) -> str:
    """``--run-name``, else the resumed checkpoint's, else ``{robot}__{recipe}__{seed}__{time}``."""
    return (cfg.run_name or (state or {}).get("run_name")
            or f"{robot_name}__{cfg.recipe}__{cfg.seed}__{time.strftime('%Y%m%d-%H%M%S')}")


def open_run_dir(cfg, name: str, *, checkpoints: bool = True) -> str:
    """``runs_dir/name`` (with ``checkpoints/``), holding the config as ``config.json``."""
    run_dir = os.path.join(cfg.runs_dir, name)
    os.makedirs(os.path.join(run_dir, "checkpoints") if checkpoints else run_dir, exist_ok=True)
    with open(os.path.join(run_dir, "config.json"), "w") as f:
        json.dump(dataclasses.asdict(cfg), f, indent=2)
    return run_dir


def learner_threads(requested: int, workers: int = 0) -> int:
    """``requested``, or 0: min(2, CPU count) less one per collection worker, at least 1
    (oversubscribed torch threads spin-wait on a 2-core machine)."""
    return requested or max(1, min(2, os.cpu_count() or 1) - workers)


@dataclass
class RunConfig:
    """The fields every recipe has: which run, on which robot and tasks, evaluated how long,
    written where. A recipe's ``Config`` subclasses this (or ``TrainConfig``) and redeclares a
    field only to change its default or say what it means there."""

    checkpoint_format: ClassVar[str | None] = None
    """The format this recipe's checkpoints record (``pipeline.evaluation.policies.families``
    reads each); None: the method saves no checkpoint (Ref-Only). A class constant, not a
    field: no command line sets it."""

    preset: str = "quick"
    """smoke (seconds, for tests), quick (the make-train scale) or paper (the paper's scale)."""
    recipe: str = ""
    """The file ``recipes/<recipe>.py`` and the run names' recipe part; variants set their own."""
    method: str = ""
    """The method's label in results and plots."""
    robot: str = "a1"
    """a1 (ships with pybullet) or lite3 (needs --urdf or LITE3_URDF)."""
    urdf: str | None = None
    experiment: str = "forward"
    """forward: train FL/FR hip+knee, test HL/HR; diagonal: all 12 joints at heading pi/4;
    stuck1..stuck6: tasks of 1..6 stuck joints, 8 drawn combinations to train on, 8 held out."""
    seed: int = ranged(0, NON_NEGATIVE)
    speed: float = ranged(0.5, POSITIVE)
    """Target speed (m/s)."""
    eval_seconds: float = ranged(10.0, POSITIVE)
    """Length of each evaluation episode (Fig. 3's cells)."""
    runs_dir: str = "runs"
    run_name: str | None = None


@dataclass
class TrainConfig(RunConfig):
    """``RunConfig`` and what every learning recipe adds: its action, episodes, evaluation
    seeds, threads, logger and resume."""

    checkpoint_format: ClassVar[str | None] = CHECKPOINT_FORMAT

    residual: str = "joint"
    """What the action means: joint (RAG + residual), foothold (IK of RAG feet + offset, m),
    standing (standing pose + residual: no RAG)."""
    episode_seconds: float = ranged(10.0, POSITIVE)
    """Length of a training (or dataset) episode."""
    residual_bound: float = ranged(DEFAULT_RESIDUAL_BOUND, POSITIVE)
    """Largest residual per joint (rad; the paper gives none)."""
    eval_seeds: tuple[int, ...] = ranged((0, 1, 2), NON_NEGATIVE)
    """Evaluation seeds of the learned policy (Ref-Only is deterministic: one episode per cell)."""
    torch_threads: int = ranged(0, NON_NEGATIVE)
    """The learner's torch intra-op threads; 0: min(2, CPU count), less one per collection worker."""
    logger: str = "wandb"
    """wandb (offline when no WANDB_API_KEY), csv or none."""
    fault_kind: str = "stuck"
    """The fault of the training episodes (a registered kind: stuck, the paper's, free or weak;
    pipeline/world/faults/). Values come from the kind's range at the curriculum's level
    (Table IV's angles for stuck). The evaluation keeps Fig. 3's stuck cases."""
    resume: str | None = None
    """A checkpoint of this recipe to continue from (weights, optimizer, counters, RNG)."""
