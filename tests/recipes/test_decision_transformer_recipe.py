"""recipes/decision_transformer.py: bad settings (fast tier); end to end at the smoke preset, and the
comparison reading it (slow tier). The DT's dataset, loss and run-time context: tests/pipeline/learn."""

from __future__ import annotations

import importlib
import json
import os

import pytest

dt = importlib.import_module("recipes.decision_transformer")


@pytest.fixture(scope="module")
def dt_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("dt")
    common = ["--preset", "smoke", "--runs-dir", str(root / "runs"), "--experts-dir", str(root / "experts")]
    first = dt.main(dt.parse([*common, "--run-name", "dt0"]))
    manifest = os.path.join(first["dataset"], "manifest.json")
    made = os.path.getmtime(manifest)
    second = dt.main(dt.parse([*common, "--run-name", "dt1", "--seed", "1"]))
    return root, first, second, made


@pytest.mark.slow
def test_smoke_run_trains_experts_a_dataset_and_a_dt_tested_on_unseen_legs(dt_runs):
    root, first, _, _ = dt_runs
    results = json.loads(open(os.path.join(first["run_dir"], "results.json")).read())
    assert results["method"] == "DT" and first["updates"] == 20
    assert set(results["splits"]) == {"train", "test"}
    assert {r["task"] for r in results["records"] if r["split"] == "test"} == {"HL_hip", "HL_knee", "HR_hip",
                                                                                "HR_knee"}
    assert set(results["experts"]) == {"FL_hip", "FL_knee", "FR_hip", "FR_knee"}  # training tasks only
    for expert in results["experts"].values():
        assert 0.0 <= expert["expert_MELV"] <= 1.0 and expert["episodes"] == 2
    assert results["target_return"] == pytest.approx(results["dataset"]["return_max"])
    assert {"train", "evaluate"} <= set(results["wall_s"])


@pytest.mark.slow
def test_a_second_seed_reuses_the_experts_and_the_dataset(dt_runs):
    root, first, second, made = dt_runs
    assert second["dataset"] == first["dataset"]
    assert os.path.getmtime(os.path.join(first["dataset"], "manifest.json")) == made
    assert len([d for d in os.listdir(root / "experts") if "dt_expert" in d]) == 4


@pytest.mark.slow
def test_the_comparison_accepts_dt_runs_and_times_their_step(dt_runs, tmp_path):
    from pipeline.evaluation.compare import compare

    _, first, second, _ = dt_runs
    result = compare([first["run_dir"], second["run_dir"]], str(tmp_path / "cmp"), inference_calls=20)
    dt_rows = result["summary"]["DT"]
    assert dt_rows["test"]["cells"] == 8 and set(dt_rows["test"]["MELV_per_run"]) == {"dt0", "dt1"}
    assert result["inference"]["DT"]["median_ms"] > 0
    assert (tmp_path / "cmp" / "fig6_boxes.png").is_file()


def test_bad_dt_settings_stop_before_anything_is_written(tmp_path):
    from pipeline.learn.validation import ConfigError

    with pytest.raises(ConfigError, match="unknown target_return 'best'"):
        dt.main(dt.parse(["--preset", "smoke", "--runs-dir", str(tmp_path), "--experts-dir",
                          str(tmp_path / "e"), "--target-return", "best"]))
    with pytest.raises(ConfigError, match="context 0 is out of range"):
        dt.main(dt.parse(["--preset", "smoke", "--runs-dir", str(tmp_path), "--context", "0"]))
    assert not any(tmp_path.iterdir())


@pytest.mark.slow
def test_rollout_and_evaluate_read_a_dt_checkpoint_and_export_refuses_it(dt_runs, tmp_path, capsys):
    from pipeline import evaluate, export, rollout
    from pipeline.evaluation.policies import DT, load_policy

    _, first, _, _ = dt_runs
    ckpt = os.path.join(first["run_dir"], "checkpoints", "last.pt")
    assert (load_policy(ckpt).family, load_policy(ckpt).method) == (DT, "DT")
    assert rollout.main(["--policy", ckpt, "--stuck", "HR_knee=2.1", "--seconds", "0.3",
                         "--out", str(tmp_path / "roll")]) == 0
    assert json.loads((tmp_path / "roll" / "metrics.json").read_text())["policy"] == "DT"
    assert evaluate.main(["--checkpoint", ckpt, "--seeds", "0", "--out", str(tmp_path / "eval")]) == 0
    capsys.readouterr()
    assert export.main(["--checkpoint", ckpt, "--out", str(tmp_path / "onnx")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Decision Transformer checkpoint (DT); it cannot be exported" in err[0]
