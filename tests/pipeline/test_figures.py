"""``python -m pipeline.figures``: each scenario figure from tiny runs trained in the test."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from pipeline import figures


@pytest.fixture(scope="module")
def smoke_figures(tmp_path_factory):
    root = tmp_path_factory.mktemp("figures")
    code = figures.main(["all", "--train", "--preset", "smoke", "--runs-dir", str(root / "runs"),
                         "--out", str(root / "out")])
    assert code == 0
    return root


def test_fig5_draws_both_methods_with_their_clearance(smoke_figures):
    out = smoke_figures / "out"
    assert (out / "fig5_foot_trajectories.png").stat().st_size > 10_000
    summary = json.loads((out / "fig5.json").read_text())
    assert set(summary["methods"]) == {"NoRef+MetaRL", "Ref+MetaRL"}
    for method in summary["methods"].values():
        clearance = method["foot_clearance"]
        assert clearance["swings"] >= 0 and clearance["mean"] >= 0.0
        assert 0.0 <= method["MELV"] <= 1.0


def test_a_second_call_reuses_the_trained_runs(smoke_figures, capsys):
    code = figures.main(["fig5", "--preset", "smoke", "--runs-dir", str(smoke_figures / "runs"),
                         "--out", str(smoke_figures / "again")])
    assert code == 0 and "comparison runs" not in capsys.readouterr().err


@pytest.mark.parametrize("args, expected", [
    (["fig7", "--out", "x"], "invalid choice: 'fig7'"),
    (["fig5", "--preset", "smoke", "--out", "x"], "fig5 needs the finished run(s)"),
])
def test_bad_figure_or_missing_run_is_one_line_and_exit_2(tmp_path, args, expected):
    cmd = [sys.executable, "-m", "pipeline.figures", *args, "--runs-dir", str(tmp_path / "none")]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    lines = [ln for ln in done.stderr.splitlines() if ln.strip() and "pybullet build time" not in ln]
    assert done.returncode == 2 and len(lines) == 1 and expected in lines[0], done.stderr
