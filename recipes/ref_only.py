"""Ref-Only: the RAG alone, no learning; the lower bound of every comparison.

    python recipes/ref_only.py [--preset smoke|quick|paper] [--robot a1] [--experiment forward]

It writes ``runs/<name>/`` with ``config.json``, ``results.json`` and ``fig3_bars.png`` in
the same format as the learning recipes, so ``pipeline.compare`` reads it like any run.
Ref-Only is deterministic (the RAG reads clean contacts), so one evaluation seed suffices.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time
from dataclasses import dataclass

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pipeline.cli import parse_config, run_recipe  # noqa: E402
from pipeline.evaluation.evaluate import evaluate, format_table, write_results  # noqa: E402
from pipeline.learn.runspec import RunSpec  # noqa: E402
from pipeline.learn.tasks import task_splits  # noqa: E402
from pipeline.learn.validation import validate_config  # noqa: E402
from pipeline.world.robots import make_robot  # noqa: E402

PRESETS = {"smoke": dict(eval_seconds=1.0), "quick": {}, "paper": {}}


@dataclass
class Config:
    preset: str = "quick"
    """smoke (a 1 s episode per case, for tests), quick or paper (10 s, as every recipe)."""
    recipe: str = "ref_only"
    method: str = "Ref-Only"
    robot: str = "a1"
    urdf: str | None = None
    experiment: str = "forward"
    """forward (train FL/FR, test HL/HR) or diagonal (all 12 joints at heading pi/4)."""
    seed: int = 0
    """Only the run name's; Ref-Only has no randomness."""
    speed: float = 0.5
    eval_seconds: float = 10.0
    adapt_steps: int = 50
    """Unused (no adaptation); kept so the config reads like the other recipes'."""
    runs_dir: str = "runs"
    run_name: str | None = None


def main(cfg: Config) -> dict:
    validate_config(cfg)
    splits = task_splits(cfg.experiment)
    robot = make_robot(cfg.robot, cfg.urdf)
    name = cfg.run_name or f"{robot.name}__{cfg.recipe}__{cfg.seed}__{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir = os.path.join(cfg.runs_dir, name)
    os.makedirs(run_dir, exist_ok=True)
    with open(os.path.join(run_dir, "config.json"), "w") as f:
        json.dump(dataclasses.asdict(cfg), f, indent=2)
    start = time.perf_counter()
    env_config = RunSpec(dataclasses.asdict(cfg)).eval_env_config()
    results = evaluate(None, robot, splits=splits, env_config=env_config)
    results.update({"run": name, "frames": 0, "updates": 0,
                    "wall_s": {"evaluate": round(time.perf_counter() - start, 1)}})
    write_results(results, run_dir, f"{robot.name}: {name}")
    print(format_table(results, run_dir))
    return {"run_dir": run_dir, "results": results}


def parse(argv: list[str] | None = None) -> Config:
    return parse_config(Config, PRESETS, argv)


if __name__ == "__main__":
    run_recipe(main, Config, PRESETS, __doc__)
