"""Shared fixtures: one torch thread (the envs are tiny) and the Lite3 URDF when present."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
import torch

from pipeline.world.robots import LITE3_ENV_VAR

torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the recipes are scripts in recipes/, imported as modules by the tests

# CI clones the repository elsewhere with ``shared/`` beside it.
SHARED_LITE3_URDF = Path(__file__).resolve().parents[1].parent / "shared/robots/lite3/urdf/Lite3.urdf"


REQUIRE_LITE3_VAR = "MOTORSTUCK_REQUIRE_LITE3"
"""Set it (to anything) where the Lite3 cases must run: a missing URDF then fails them."""


@pytest.fixture(scope="session")
def lite3_urdf() -> str:
    """Path to Lite3's URDF (``$LITE3_URDF`` first); skips the test when it is absent."""
    path = Path(os.environ.get(LITE3_ENV_VAR) or SHARED_LITE3_URDF)
    if not path.is_file():
        if os.environ.get(REQUIRE_LITE3_VAR):  # a moved URDF is then a failure, not five skips
            pytest.fail(f"Lite3 URDF not found at {path}, and {REQUIRE_LITE3_VAR} is set")
        pytest.skip(f"Lite3 URDF not found at {path} (set {LITE3_ENV_VAR})")
    return str(path)


# The micro end-to-end run of the fast tier: 160 frames (two rounds), four gradient steps, and
# 0.2 s evaluation episodes. It checks that the parts fit, not that anything learns.
MICRO = ("--preset", "smoke", "--total-frames", "160", "--warmup-frames", "40", "--eval-seconds", "0.2")


def micro_flags(config_class) -> list[str]:
    """MICRO, less the flags a recipe's config does not have (ref_only trains nothing)."""
    fields = set(config_class.__dataclass_fields__)
    pairs = zip(MICRO[::2], MICRO[1::2])
    return [x for flag, value in pairs if flag[2:].replace("-", "_") in fields for x in (flag, value)]


def recipe_module(name: str):
    import importlib

    return importlib.import_module(f"recipes.{name}")


class MicroRuns:
    """Micro runs made on first use and shared by the tests of one worker process."""

    def __init__(self, root: Path):
        self.root, self.made = root, {}

    def get(self, recipe: str = "meta_sac", *extra: str) -> dict:
        key = (recipe, *extra)
        if key not in self.made:
            from pipeline.cli import parse_config

            module = recipe_module(recipe)
            name = "__".join([recipe, *(e.strip("-") for e in extra)])
            argv = [*micro_flags(module.Config), *extra, "--runs-dir", str(self.root), "--run-name", name]
            self.made[key] = module.main(parse_config(module.Config, module.PRESETS, argv))
        return self.made[key]


@pytest.fixture(scope="session")
def micro_runs(tmp_path_factory) -> MicroRuns:
    return MicroRuns(tmp_path_factory.mktemp("micro"))


def run_cli(entry, argv: list[str], monkeypatch, capsys) -> tuple[int, str, str]:
    """An entry point in-process as the shell would run it: ``entry()`` reads ``sys.argv``.
    Returns (exit code, stdout, stderr); one subprocess per entry point proves the real exit."""
    monkeypatch.setattr(sys, "argv", ["prog", *argv])
    try:
        entry()
        code = 0
    except SystemExit as exit_:
        code = exit_.code if isinstance(exit_.code, int) else 1
    out = capsys.readouterr()
    return code, out.out, out.err


def untrained_run(run_dir: Path, recipe: str = "meta_sac", *flags: str) -> Path:
    """A run folder as a recipe leaves it (config.json, checkpoints/last.pt) with untrained networks
    of the recipe's smoke sizes: the fixture of the figure tests that need a policy, not a learned one."""
    import dataclasses
    import json

    from pipeline.cli import parse_config
    from pipeline.learn.agent import Agent
    from pipeline.learn.checkpoint import save_checkpoint
    from pipeline.learn.runspec import RunSpec

    module = recipe_module(recipe)
    cfg = parse_config(module.Config, module.PRESETS, ["--preset", "smoke", *flags])
    config = dataclasses.asdict(cfg)
    torch.manual_seed(0)
    agent = Agent(RunSpec(config).agent_config())
    (run_dir / "checkpoints").mkdir(parents=True)
    (run_dir / "config.json").write_text(json.dumps(config))
    save_checkpoint(str(run_dir / "checkpoints" / "last.pt"), {"config": config, "agent": agent.state_dict()})
    return run_dir


def assert_png_drawn(path, min_shape=(300, 400)) -> None:
    """A real picture: big enough, and not blank (ink on at least 2 % of it, several colours)."""
    from matplotlib.image import imread

    image = imread(str(path))[..., :3]
    assert image.shape[0] >= min_shape[0] and image.shape[1] >= min_shape[1], image.shape
    ink = (image < 0.95).any(axis=-1).mean()
    assert ink > 0.02, f"{path}: {ink:.1%} of the pixels drawn"
    assert len({tuple(c) for c in image.reshape(-1, 3)[::97].round(2)}) > 5, f"{path}: too few colours"
