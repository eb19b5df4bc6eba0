"""Which tasks a run trains and is evaluated on, read from its experiment
(``pipeline.learn.experiments``: one file per experiment).

Below both the config checks (``validation``) and the saved-config reader (``runspec``),
which each need them.
"""

from __future__ import annotations

from pipeline.learn.experiments import experiments, get_experiment
from pipeline.world.errors import ConfigError

TASK_SETS = tuple(experiments())
"""Every ``--experiment`` choice: forward and diagonal (the paper's single-joint experiments),
stuckK (Fig. 11's tasks of K stuck joints), hidden (faults one state shows little of)."""


def task_splits(experiment: str) -> dict[str, tuple[str, ...]]:
    """Forward: train on the FL/FR hips and knees, test on HL/HR. Diagonal: all 12 joints.
    stuckK: K stuck joints per task, 8 drawn combinations to train on and 8 held out. Hidden: the
    front hips and knees weak, free or offset, held out by value (its ``split_cases``)."""
    return dict(get_experiment(experiment).splits)


VALIDATION = "validation"
"""The validation split's name in results (records, summaries, comparisons)."""


def validation_split(experiment: str) -> dict | None:
    """The experiment's validation split, what settings are chosen on: ``{"tasks", "cases"}``. For
    forward, the training joints at ``VALIDATION_CASES`` (angles Fig. 3's cases do not use); None
    for the experiments without one."""
    return get_experiment(experiment).validation()


def split_cases(experiment: str) -> dict[str, dict] | None:
    """Per split, the evaluation's cases (``{split: {case: values}}``) where the experiment has its
    own; None where every split runs at Fig. 3's cases."""
    exp = get_experiment(experiment)
    return exp.cases() if exp.split_cases else None


def heading(experiment: str) -> float:
    """The experiment's commanded heading (rad): pi/4 for diagonal, else 0."""
    return get_experiment(experiment).heading


def training_tasks(experiment: str, train_tasks: str) -> list[str]:
    """The tasks a run trains on: the experiment's training tasks (``train``), all its tasks
    (``all``), or one of them by name (a per-task expert, e.g. the DT's); ``ConfigError`` else."""
    splits = task_splits(experiment)
    every = list(dict.fromkeys(t for split in splits.values() for t in split))
    if train_tasks == "train":
        return list(splits["train"])
    if train_tasks == "all":
        return every
    if train_tasks in every:
        return [train_tasks]
    raise ConfigError(f"unknown train_tasks {train_tasks!r}; valid choices: train, all, or one task of "
                      f"experiment {experiment}: {', '.join(every)}")
