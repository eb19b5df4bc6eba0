"""Ref-Only: the RAG alone, no learning; the lower bound of every comparison.

    python recipes/ref_only.py [--preset smoke|quick|paper] [--robot a1] [--experiment forward]

It writes ``runs/<name>/`` with ``config.json``, ``results.json`` and ``fig3_bars.png`` in
the same format as the learning recipes, so ``pipeline.compare`` reads it like any run.
Ref-Only is deterministic (the RAG reads clean contacts), so one evaluation seed suffices.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

from pipeline.cli import parse_config, run_recipe
from pipeline.evaluation.evaluate import evaluate
from pipeline.evaluation.methods import Method, register
from pipeline.evaluation.run_report import finish_run
from pipeline.learn.run_setup import (
    RunConfig,
    open_run_dir,
    run_name,
)
from pipeline.learn.runspec import RunSpec
from pipeline.learn.validation import (
    NON_NEGATIVE,
    POSITIVE,
    ranged,
    validate_config,
)
from pipeline.world.robots import make_robot

PRESETS = {"smoke": dict(eval_seconds=1.0), "quick": {}, "paper": {}}


@dataclass
class Config(RunConfig):
    preset: str = "quick"
    """smoke (a 1 s episode per case, for tests), quick or paper (10 s, as every recipe)."""
    recipe: str = "ref_only"
    method: str = "Ref-Only"
    seed: int = ranged(0, NON_NEGATIVE)
    """Only the run name's; Ref-Only has no randomness."""
    adapt_steps: int = ranged(50, POSITIVE)
    """Unused (no adaptation); kept so the config reads like the other recipes'."""


METHOD = register(Method.of(Config, color="C0", order=0))


def main(cfg: Config) -> dict:
    validate_config(cfg)
    robot = make_robot(cfg.robot, cfg.urdf)
    name = run_name(cfg, robot.name)
    run_dir = open_run_dir(cfg, name, checkpoints=False)
    start = time.perf_counter()
    spec = RunSpec(dataclasses.asdict(cfg))
    results = evaluate(None, robot, **spec.evaluation())
    results.update({"run": name, "frames": 0, "updates": 0,
                    "wall_s": {"evaluate": round(time.perf_counter() - start, 1)}})
    finish_run(results, run_dir, robot.name, name)
    return {"run_dir": run_dir, "results": results}


def parse(argv: list[str] | None = None) -> Config:
    return parse_config(Config, PRESETS, argv)


if __name__ == "__main__":
    run_recipe(main, Config, PRESETS, __doc__)
