"""Which tasks a run trains and is evaluated on: the experiments' task sets.

Below both the config checks (``validation``) and the saved-config reader (``runspec``),
which each need them.
"""

from __future__ import annotations

from pipeline.world.errors import ConfigError
from pipeline.world.faults import DIAGONAL_TASKS, FORWARD_TEST, FORWARD_TRAIN, VALIDATION_CASES, combo_splits

TASK_SETS = ("forward", "diagonal", *(f"stuck{k}" for k in range(1, 7)))
"""forward and diagonal (the paper's single-joint experiments); stuckK: Fig. 11's tasks of
K stuck joints (``pipeline.world.faults.combo_splits``)."""


def task_splits(experiment: str) -> dict[str, tuple[str, ...]]:
    """Forward: train on the FL/FR hips and knees, test on HL/HR. Diagonal: all 12 joints.
    stuckK: K stuck joints per task, 8 drawn combinations to train on and 8 held out."""
    if experiment == "forward":
        return {"train": FORWARD_TRAIN, "test": FORWARD_TEST}
    if experiment == "diagonal":
        return {"train": DIAGONAL_TASKS}
    if experiment in TASK_SETS and experiment.startswith("stuck"):
        return combo_splits(int(experiment[len("stuck"):]))
    raise ConfigError(f"unknown experiment {experiment!r}; valid choices: {', '.join(TASK_SETS)}")


VALIDATION = "validation"
"""The validation split's name in results (records, summaries, comparisons)."""


def validation_split(experiment: str) -> dict | None:
    """The experiment's validation split, what settings are chosen on: ``{"tasks", "cases"}``. For
    forward, the training joints at ``VALIDATION_CASES`` (angles Fig. 3's cases do not use); None
    for the experiments without one."""
    task_splits(experiment)  # an unknown experiment fails here, as everywhere
    if experiment == "forward":
        return {"tasks": list(FORWARD_TRAIN), "cases": {k: dict(v) for k, v in VALIDATION_CASES.items()}}
    return None


def training_tasks(experiment: str, train_tasks: str) -> list[str]:
    """The tasks a run trains on: the experiment's training tasks (``train``), all its tasks
    (``all``), or one of them by name (a per-task expert, e.g. the DT's); ``ConfigError`` else."""
    splits = task_splits(experiment)
    every = [t for split in splits.values() for t in split]
    if train_tasks == "train":
        return list(splits["train"])
    if train_tasks == "all":
        return every
    if train_tasks in every:
        return [train_tasks]
    raise ConfigError(f"unknown train_tasks {train_tasks!r}; valid choices: train, all, or one task of "
                      f"experiment {experiment}: {', '.join(every)}")
