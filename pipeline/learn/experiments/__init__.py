"""The experiments a run can train and be evaluated on (``--experiment NAME``), and their registry.

An ``Experiment`` says which tasks train, which are held out for the test, which tasks and fault
values form its validation split (what settings are chosen on), at which fault values its
evaluation runs (Fig. 3's cases for the paper's experiments), and the commanded heading. A new
experiment is one file in this package that calls ``register``; the package is walked once, so no
list needs a line.
"""

from __future__ import annotations

import copy
import importlib
import pkgutil
from dataclasses import dataclass, field

from pipeline.world.errors import ConfigError
from pipeline.world.faults import CASES


@dataclass(frozen=True)
class Experiment:
    name: str
    splits: dict[str, tuple[str, ...]]
    """Split name -> its tasks; ``train`` is what runs train on, the others are held out (``test``)."""
    validation_tasks: tuple[str, ...] = ()
    """The validation split's tasks (none: the experiment has no validation split)."""
    validation_cases: dict = field(default_factory=dict)
    """The validation split's fault values, in ``case_fault``'s form; none of them an evaluation case."""
    split_cases: dict = field(default_factory=dict)
    """Per split, its evaluation's fault values by case name, in ``case_fault``'s form; empty: every
    split at Fig. 3's cases (the paper's experiments). Case names are unique across the splits."""
    heading: float = 0.0
    """The commanded direction of motion (rad; 0: straight ahead)."""
    order: int = 100
    """Where it sits in ``--experiment``'s list of choices (the paper's experiments first)."""

    def cases(self) -> dict[str, dict]:
        """Every split's evaluation cases: ``{split: {case: values}}``."""
        source = self.split_cases or dict.fromkeys(self.splits, CASES)
        return {split: copy.deepcopy(source[split]) for split in self.splits}

    def validation(self) -> dict | None:
        """``{"tasks", "cases"}``, or None for an experiment without a validation split."""
        if not self.validation_tasks:
            return None
        return {"tasks": list(self.validation_tasks),
                "cases": copy.deepcopy(self.validation_cases)}


_REGISTRY: dict[str, Experiment] = {}


def register(experiment: Experiment) -> Experiment:
    if experiment.name in _REGISTRY:
        raise ValueError(f"experiment {experiment.name!r} is registered twice")
    if experiment.split_cases and set(experiment.split_cases) != set(experiment.splits):
        raise ValueError(f"experiment {experiment.name!r} gives cases for {sorted(experiment.split_cases)}, "
                         f"its splits are {sorted(experiment.splits)}")
    names = [c for cases in experiment.split_cases.values() for c in cases]
    names += list(experiment.validation_cases)
    if len(names) != len(set(names)):
        raise ValueError(f"experiment {experiment.name!r} names a case twice: {names}")
    _REGISTRY[experiment.name] = experiment
    return experiment


def _discover() -> None:
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{module.name}")


def experiments() -> dict[str, Experiment]:
    """Every registered experiment by name, in ``order``."""
    return dict(sorted(_REGISTRY.items(), key=lambda item: item[1].order))


def get_experiment(name: str) -> Experiment:
    if name not in _REGISTRY:
        raise ConfigError(f"unknown experiment {name!r}; valid choices: {', '.join(experiments())}")
    return _REGISTRY[name]


_discover()
