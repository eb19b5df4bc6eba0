"""Run logging: fixed metric names to wandb / CSV (TorchRL loggers) and the run's time totals."""

from __future__ import annotations

import csv
import os
from collections import defaultdict

from torchrl._utils import timeit


class MetricLog:
    """Fixed metric names to wandb / CSV (via TorchRL loggers) and an in-memory history."""

    def __init__(self, kind: str, run_dir: str, run_name: str, config: dict, project: str = "motorstuck"):
        self.history: dict[str, list[tuple[int, float]]] = defaultdict(list)
        self.logger = None
        if kind == "wandb":
            from torchrl.record.loggers import WandbLogger

            offline = not os.environ.get("WANDB_API_KEY")
            if offline:
                os.environ.setdefault("WANDB_MODE", "offline")
            # wandb prints a banner and, at the end, a 30-line history of every metric; the run
            # folder (printed by the recipe) holds its files. WANDB_SILENT=false brings it back.
            os.environ.setdefault("WANDB_SILENT", "true")
            self.logger = WandbLogger(exp_name=run_name, offline=offline, save_dir=run_dir,
                                      project=project, config=config, log_env_packages=False)
        elif kind == "csv":
            from torchrl.record.loggers import CSVLogger

            self.logger = CSVLogger(exp_name=run_name, log_dir=run_dir)
            self.logger.log_hparams({k: str(v) for k, v in config.items()})
        self.run_dir = run_dir

    def log(self, metrics: dict[str, float], step: int) -> None:
        for name, value in metrics.items():
            self.history[name].append((step, float(value)))
            if self.logger is not None:
                self.logger.log_scalar(name, float(value), step=step)

    def write_csv(self, path: str) -> None:
        names = sorted(self.history)
        rows: dict[int, dict[str, float]] = defaultdict(dict)
        for name in names:
            for step, value in self.history[name]:
                rows[step][name] = value
        tmp = path + ".tmp"
        with open(tmp, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["frames", *names])
            for step in sorted(rows):
                writer.writerow([step, *(rows[step].get(n, "") for n in names)])
        os.replace(tmp, path)

    def close(self) -> None:
        if self.logger is not None and hasattr(self.logger, "experiment"):
            finish = getattr(self.logger.experiment, "finish", None)
            if finish is not None:
                finish()


class RunClock:
    """Time totals of a run's phases (``collect``, ``update``), measured with TorchRL's ``timeit``.

    ``timeit`` keeps one process-wide registry, so each clock uses its own name prefix and
    adds the totals a resumed run's checkpoint carried (``restored``).
    """

    _runs = 0

    def __init__(self, restored: dict[str, float] | None = None):
        RunClock._runs += 1
        self.prefix = f"motorstuck-run{RunClock._runs}/"
        self.restored = dict(restored or {})

    def __call__(self, name: str) -> timeit:
        return timeit(self.prefix + name)

    def add(self, name: str, seconds: float) -> None:
        """Add time measured by hand (a span that a ``with`` block cannot wrap, e.g. a whole loop
        whose checkpoints must already carry it)."""
        self.restored[name] = self.restored.get(name, 0.0) + seconds

    @property
    def totals(self) -> dict[str, float]:
        measured = {k[len(self.prefix):]: v for k, v in timeit.todict(percall=False).items()
                    if k.startswith(self.prefix)}
        names = set(measured) | set(self.restored)
        return {n: self.restored.get(n, 0.0) + measured.get(n, 0.0) for n in sorted(names)}
