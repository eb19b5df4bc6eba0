"""The trained runs the scenario figures read: a recipe, a seed and the flags that make
the run what a figure needs (``--experiment diagonal``, ``--terrain rough``, ...).

A run's folder is the comparison harness's name (``<recipe>__<preset>__seed<N>``) with
the run's tag appended, so two figures that need the same model share one run.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from pipeline.evaluation.compare import job_command, run_jobs, run_name


@dataclass(frozen=True)
class FigureRun:
    recipe: str
    seed: int = 0
    args: tuple[str, ...] = ()
    """Recipe flags beyond ``--preset`` and ``--seed``."""
    tag: str = ""
    """Appended to the run's folder name; empty for a plain comparison run."""

    def name(self, preset: str) -> str:
        base = run_name(self.recipe, preset, self.seed)
        return f"{base}__{self.tag}" if self.tag else base

    def folder(self, preset: str, runs_dir: str) -> str:
        return os.path.join(runs_dir, self.name(preset))

    def finished(self, preset: str, runs_dir: str, *, checkpoint: bool = True) -> bool:
        """The run's ``results.json`` is there, and its last checkpoint unless ``checkpoint``
        is False (a figure that reads only the run's own evaluation)."""
        d = self.folder(preset, runs_dir)
        return (os.path.isfile(os.path.join(d, "results.json"))
                and (not checkpoint or os.path.isfile(os.path.join(d, "checkpoints", "last.pt"))))


DIAGONAL = FigureRun("meta_sac", 0, ("--experiment", "diagonal"), "diagonal")
"""Figs. 8 and 10(a): Ref+MetaRL on all 12 joints at heading pi/4."""
ROUGH = FigureRun("meta_sac", 0, ("--terrain", "rough"), "rough")
"""Fig. 9: Ref+MetaRL on the forward tasks, trained and evaluated on the rough heightfield."""
STUCK = {k: FigureRun("meta_sac", 0, ("--experiment", f"stuck{k}"), f"stuck{k}") for k in range(1, 7)}
"""Fig. 11 (and Fig. 12 with k = 2): Ref+MetaRL on tasks of k stuck joints."""


def train_missing(runs, preset: str, runs_dir: str, *, checkpoint: bool = True) -> None:
    """Train the unfinished ``runs`` one at a time (a killed one resumes from its checkpoint);
    ``checkpoint`` as in ``FigureRun.finished``."""
    jobs = []
    for run in dict.fromkeys(runs):
        if not run.finished(preset, runs_dir, checkpoint=checkpoint):
            jobs.append((run.name(preset), job_command(run.recipe, run.seed, preset, runs_dir, list(run.args),
                                                       name=run.name(preset))))
    run_jobs(jobs, runs_dir, 1)
