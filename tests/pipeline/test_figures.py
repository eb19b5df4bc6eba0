"""``python -m pipeline.figures``: Fig. 10 from an untrained checkpoint and the drawing helpers (fast
tier); each scenario figure from tiny runs trained in the test (slow tier)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline import figures
from pipeline.evaluation.scenarios import fig11_k_joints
from pipeline.evaluation.scenarios.runs import ROUGH, STUCK, train_missing
from tests.conftest import assert_png_drawn, untrained_run

# Every figure but Fig. 11 through the command line (Fig. 11's six models: two of them below).
CLI_FIGURES = ["fig5", "fig8", "fig9", "fig10", "fig12"]


@pytest.fixture(scope="module")
def smoke_figures(tmp_path_factory):
    root = tmp_path_factory.mktemp("figures")
    code = figures.main([*CLI_FIGURES, "--train", "--preset", "smoke", "--runs-dir", str(root / "runs"),
                         "--out", str(root / "out")])
    assert code == 0
    return root


def read(root, name):
    return json.loads((root / "out" / name).read_text())


@pytest.mark.slow
def test_fig5_draws_both_methods_with_their_clearance(smoke_figures):
    out = smoke_figures / "out"
    assert_png_drawn(out / "fig5_foot_trajectories.png")
    summary = read(smoke_figures, "fig5.json")
    assert set(summary["methods"]) == {"NoRef+MetaRL", "Ref+MetaRL"}
    for method in summary["methods"].values():
        assert method["foot_clearance"]["mean"] >= 0.0 and 0.0 <= method["MELV"] <= 1.0
    ref = summary["methods"]["Ref+MetaRL"]["foot_clearance"]
    assert ref["swings"] > 0 and ref["mean"] > 0.0  # the RAG's trot lifts the feet, even untrained


@pytest.mark.slow
def test_fig8_has_paths_for_the_fl_joints_and_bars_for_all_12(smoke_figures):
    out = smoke_figures / "out"
    for png in ("fig8_com_trajectories.png", "fig8_bars.png"):
        assert_png_drawn(out / png)
    summary = read(smoke_figures, "fig8.json")
    assert set(summary["trajectories"]) == {"one", "two"}
    for rows in summary["trajectories"].values():
        assert set(rows) == {"FL_ab", "FL_hip", "FL_knee"}
        for method in rows.values():
            assert set(method) == {"Ref-Only", "Ref+MetaRL"}
    assert all(summary["means_over_12_joints"][c]["Ref-Only"]["tasks"] == 12 for c in ("one", "two"))


@pytest.mark.slow
def test_fig9_runs_on_rough_ground(smoke_figures):
    summary = read(smoke_figures, "fig9.json")
    assert summary["terrain"] == "rough"
    assert set(summary["trajectories"]["one"]) == {"FL_hip", "FL_knee", "HL_hip", "HL_knee"}
    assert_png_drawn(smoke_figures / "out" / "fig9_com_trajectories.png")


@pytest.mark.slow
def test_fig10_reads_a_context_per_joint_and_seed(smoke_figures):
    summary = read(smoke_figures, "fig10.json")
    confusion = np.array(summary["confusion"])
    per_joint = summary["per_joint"]
    assert per_joint == 10  # a smoke run's figure; 100 (1,200 contexts) for any other preset
    assert confusion.sum() == summary["contexts"] == 12 * per_joint
    assert (confusion.sum(axis=1) == 3 * per_joint).all()  # three joints per leg
    assert summary["misclassified"] == summary["contexts"] - np.trace(confusion)
    assert_png_drawn(smoke_figures / "out" / "fig10_latent.png")


@pytest.mark.slow
def test_fig12_fills_both_triangles_of_all_66_pairs(smoke_figures):
    summary = read(smoke_figures, "fig12.json")
    tasks = {r["task"] for r in summary["records"]}
    assert len(tasks) == 66
    assert {len(t.split("+")) for t in tasks} == {2}
    assert len(summary["training_pairs"]) == 8 and set(summary["training_pairs"]) <= tasks
    assert len(summary["records"]) == 2 * 66  # Ref-Only and the model, case one only


@pytest.mark.slow
def test_fig11_plots_metrics_against_k(smoke_figures):
    # Fig. 12's k = 2 smoke run, and the k = 6 one trained here (each k is one more such run).
    runs_dir = str(smoke_figures / "runs")
    train_missing([STUCK[6]], "smoke", runs_dir)
    dirs = {f"stuck{k}": STUCK[k].folder("smoke", runs_dir) for k in (2, 6)}
    summary = fig11_k_joints.draw(dirs, str(smoke_figures / "fig11"))
    assert set(summary["rows"]) == {"2", "6"}
    for k in (2, 6):
        splits = summary["rows"][str(k)]["splits"]
        assert all(len(t.split("+")) == k for split in splits.values() for t in split)
    assert_png_drawn(smoke_figures / "fig11" / "fig11_k_joints.png")


@pytest.mark.slow
def test_a_second_call_reuses_the_trained_runs(smoke_figures, capsys):
    code = figures.main(["fig5", "--preset", "smoke", "--runs-dir", str(smoke_figures / "runs"),
                         "--out", str(smoke_figures / "again")])
    assert code == 0 and "comparison runs" not in capsys.readouterr().err


def test_fig10_from_an_untrained_checkpoint_reads_every_context(tmp_path, monkeypatch):
    """The figure's whole path (contexts, z, recognizer, t-SNE, k-NN, picture) on 5 contexts a joint."""
    from pipeline.evaluation.scenarios import fig10_latent

    monkeypatch.setattr(fig10_latent, "SMOKE_PER_JOINT", 5)
    run = untrained_run(tmp_path / "diagonal", "meta_sac", "--experiment", "diagonal")
    summary = fig10_latent.draw({"meta_sac": str(run)}, str(tmp_path / "out"))
    confusion = np.array(summary["confusion"])
    assert summary["per_joint"] == 5 and confusion.sum() == summary["contexts"] == 60
    assert (confusion.sum(axis=1) == 15).all()  # three joints per leg, five contexts each
    assert summary["misclassified"] == 60 - np.trace(confusion)
    assert json.loads((tmp_path / "out" / "fig10.json").read_text())["contexts"] == 60
    assert_png_drawn(tmp_path / "out" / "fig10_latent.png")


def write_results_only(run, k: int, runs_dir) -> None:
    """A finished run's ``results.json`` with the keys Fig. 11 reads, and no checkpoint: the
    small files a session kept of a run whose checkpoint is gone."""
    folder = Path(run.folder("smoke", str(runs_dir)))
    folder.mkdir(parents=True)
    summary = {f"{split}/{name}": {"MELV": 0.1 * k, "MERP": 0.9}
               for split in ("train", "test") for name in ("Ref-Only", "Ref+MetaRL")}
    combo = "+".join(f"J{i}" for i in range(k))
    results = {"method": "Ref+MetaRL", "summary": summary, "splits": {"train": [combo], "test": [combo]},
               "recognizer": {"accuracy": 1.0}}
    (folder / "results.json").write_text(json.dumps(results))


def test_fig11_draws_from_kept_results_without_checkpoints_and_trains_nothing(tmp_path, capsys):
    for k, run in STUCK.items():
        write_results_only(run, k, tmp_path / "runs")
    code = figures.main(["fig11", "--train", "--preset", "smoke", "--runs-dir", str(tmp_path / "runs"),
                         "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 0 and "started" not in err, err  # the harness names each run it starts
    assert "comparison runs" not in err, err  # nor an empty bar over no runs
    assert not list((tmp_path / "runs").rglob("*.pt"))
    rows = read(tmp_path, "fig11.json")["rows"]
    assert {k: row["summary"]["test/Ref+MetaRL"]["MELV"] for k, row in rows.items()} == {
        str(k): pytest.approx(0.1 * k) for k in STUCK}


def test_a_figure_that_rolls_out_its_model_still_needs_the_checkpoint(tmp_path, capsys):
    write_results_only(ROUGH, 1, tmp_path / "runs")
    code = figures.main(["fig9", "--preset", "smoke", "--runs-dir", str(tmp_path / "runs"), "--out", "x"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "fig9 needs the finished run(s)" in err, err


@pytest.mark.parametrize("args, expected", [
    (["fig5", "--preset", "smoke", "--out", "x"], "fig5 needs the finished run(s)"),
    (["fig11", "--preset", "smoke", "--out", "x"], "fig11 needs the finished run(s)"),
    (["fig10", "--preset", "smoke", "--seed", "1", "--out", "x"], "meta_sac__smoke__seed1__diagonal"),
    (["fig8", "--preset", "smoke", "--seed", "-1", "--out", "x"], "--seed -1 is negative"),
])
def test_a_missing_run_is_one_line_and_exit_2(tmp_path, args, expected, capsys):
    code = figures.main([*args, "--runs-dir", str(tmp_path / "none")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and expected in err, err


def test_a_bad_figure_by_subprocess_is_one_line_and_exit_2(tmp_path):
    """The one subprocess of this entry point: argparse's real exit and stderr."""
    cmd = [sys.executable, "-m", "pipeline.figures", "fig7", "--out", "x",
           "--runs-dir", str(tmp_path / "none")]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert done.returncode == 2 and len(lines) == 1 and "invalid choice: 'fig7'" in lines[0], done.stderr


def test_fig12_grid_puts_ref_only_below_the_diagonal_and_the_model_above():
    from pipeline.evaluation.scenarios.fig12_pairs import pair_grid

    records = [{"task": "FL_ab+HR_knee", "method": "Ref-Only", "MELV": 0.1},
               {"task": "FL_ab+HR_knee", "method": "Ref+MetaRL", "MELV": 0.8}]
    grid = pair_grid(records, "Ref+MetaRL", "MELV")
    assert grid[0, 11] == 0.8 and grid[11, 0] == 0.1  # FL_ab is row/column 0, HR_knee 11
    assert np.isnan(grid).sum() == 144 - 2


def test_tracking_reads_progress_along_and_distance_across_the_target_line():
    from pipeline.evaluation.scenarios.common import tracking
    from pipeline.world.env_config import EnvConfig

    config = EnvConfig(heading=np.pi / 4)
    t = np.linspace(0, 1, 11)[:, None]
    along, across = np.array([1, 1]) / np.sqrt(2), np.array([-1, 1]) / np.sqrt(2)
    base = np.hstack([t * 2.0 * along + 0.3 * across, np.full_like(t, 0.26)])
    base[0, :2] = 0.0
    out = tracking(base, config)
    assert out["along_m"] == pytest.approx(2.0)
    assert out["cross_max_m"] == pytest.approx(0.3)
