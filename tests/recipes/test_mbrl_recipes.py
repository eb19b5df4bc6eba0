"""recipes/fadm.py, grbal.py and rebal.py: settings and planner sizes (fast tier); end to end at the smoke
preset, resumed, compared (slow tier). The learners, planner and controller: tests/pipeline/learn."""

from __future__ import annotations

import dataclasses
import importlib
import json
import os

import pytest

RECIPES = {name: importlib.import_module(f"recipes.{name}") for name in ("fadm", "grbal", "rebal")}


def _parse(name: str, argv: list[str]):
    module = RECIPES[name]
    return RECIPES["grbal"].parse(argv, module.Config, module.PRESETS)


@pytest.fixture(scope="module")
def mbrl_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("mbrl")
    return {name: RECIPES[name].main(_parse(name, ["--preset", "smoke", "--runs-dir", str(root),
                                                   "--run-name", name])) for name in RECIPES}


@pytest.mark.slow
@pytest.mark.parametrize("name,method", [("fadm", "FADM"), ("grbal", "GrBAL"), ("rebal", "ReBAL")])
def test_smoke_run_collects_fits_and_is_tested_on_unseen_legs(mbrl_runs, name, method):
    run = mbrl_runs[name]
    results = json.loads(open(os.path.join(run["run_dir"], "results.json")).read())
    assert results["method"] == method and run["updates"] == 2 * 3  # 2 rounds x 3 fit steps
    assert 0 < run["frames"] <= 2 * 4 * 25  # 4 training robots, 0.5 s episodes at 50 Hz
    assert {r["task"] for r in results["records"] if r["split"] == "test"} == {"HL_hip", "HL_knee", "HR_hip",
                                                                                "HR_knee"}
    assert {"collect", "fit", "evaluate"} <= set(results["wall_s"])
    config = json.loads(open(os.path.join(run["run_dir"], "config.json")).read())
    assert config["learner"] == name


@pytest.mark.slow
def test_the_comparison_accepts_the_runs_and_times_an_mpc_step(mbrl_runs, tmp_path):
    from pipeline.evaluation.compare import compare

    result = compare([r["run_dir"] for r in mbrl_runs.values()], str(tmp_path / "cmp"), inference_calls=10)
    for method in ("FADM", "GrBAL", "ReBAL"):
        assert result["summary"][method]["test"]["cells"] == 8
        assert result["inference"][method]["median_ms"] > 0
        assert "MPC" in result["inference"][method]["step"]
    assert (tmp_path / "cmp" / "fig6_boxes.png").is_file()


@pytest.mark.slow
def test_a_killed_run_resumes_from_its_last_round(tmp_path):
    grbal = RECIPES["grbal"]
    common = ["--preset", "smoke", "--runs-dir", str(tmp_path), "--run-name", "r", "--eval-seconds", "0.1"]
    first = grbal.main(grbal.parse([*common, "--rounds", "1"]))
    checkpoint = os.path.join(first["run_dir"], "checkpoints", "last.pt")
    resumed = grbal.main(grbal.parse([*common, "--rounds", "2", "--resume", checkpoint]))
    assert resumed["updates"] == 2 * first["updates"]
    assert resumed["frames"] > first["frames"]


def test_bad_settings_stop_before_anything_is_written(tmp_path):
    from pipeline.learn.validation import ConfigError

    grbal = RECIPES["grbal"]
    with pytest.raises(ConfigError, match="unknown learner 'pets'"):
        grbal.main(grbal.parse(["--preset", "smoke", "--runs-dir", str(tmp_path), "--learner", "pets"]))
    with pytest.raises(ConfigError, match="top-k 20 is more than candidates 16"):
        grbal.main(grbal.parse(["--preset", "smoke", "--runs-dir", str(tmp_path), "--top-k", "20"]))
    with pytest.raises(ConfigError, match="horizon 0 is out of range"):
        grbal.main(grbal.parse(["--preset", "smoke", "--runs-dir", str(tmp_path), "--horizon", "0"]))
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("name", ["fadm", "grbal", "rebal"])
@pytest.mark.parametrize("preset", ["quick", "paper"])
def test_the_inference_bench_times_the_recipes_own_planner_sizes(name, preset):
    from pipeline.benchmarks.inference import MPC_SIZES

    config = dataclasses.asdict(_parse(name, ["--preset", preset]))
    for field, value in MPC_SIZES[name][preset].items():
        assert config[field] == value, (name, preset, field)


@pytest.mark.slow
def test_every_command_reads_an_mpc_checkpoint_and_export_refuses_it_in_one_line(mbrl_runs, tmp_path, capsys):
    from pipeline import evaluate, export, rollout
    from pipeline.evaluation.policies import MPC, load_policy

    ckpt = os.path.join(mbrl_runs["fadm"]["run_dir"], "checkpoints", "last.pt")
    policy = load_policy(ckpt)
    assert (policy.family, policy.method, policy.residual) == (MPC, "FADM", "joint")
    assert rollout.main(["--policy", ckpt, "--stuck", "HL_knee=2.1", "--seconds", "0.3",
                         "--out", str(tmp_path / "roll")]) == 0
    metrics = json.loads((tmp_path / "roll" / "metrics.json").read_text())
    assert metrics["policy"] == "FADM" and metrics["steps"] == 15
    assert evaluate.main(["--checkpoint", ckpt, "--seeds", "0", "--out", str(tmp_path / "eval")]) == 0
    assert json.loads((tmp_path / "eval" / "results.json").read_text())["method"] == "FADM"
    capsys.readouterr()
    assert export.main(["--checkpoint", ckpt, "--out", str(tmp_path / "onnx")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "model-based (MPC) checkpoint (FADM); it cannot be exported" in err[0]
    assert not (tmp_path / "onnx").exists()
