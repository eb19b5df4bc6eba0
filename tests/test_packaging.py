"""The wheel: a non-editable ``pip install .`` into a fresh venv ships the recipes, so a recipe runs
and the method registry is complete outside the checkout."""

from __future__ import annotations

import json
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_a_non_editable_install_runs_a_recipe_and_lists_every_method(tmp_path):
    from pipeline.evaluation.methods import recipe_names

    fresh = tmp_path / "venv"
    venv.create(fresh, with_pip=True)
    python = fresh / "bin" / "python"
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    # The dependencies from this environment's site-packages (a path line: its .pth files, the
    # checkout's editable finder among them, are not run), the project itself from the wheel.
    Path(site, "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    # The wheel is built here (this environment's setuptools), then installed there like any wheel.
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                            "-w", str(tmp_path / "dist"), str(ROOT)],
                           capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stderr[-2000:]
    wheel = next((tmp_path / "dist").glob("motorstuck-*.whl"))
    install = subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", str(wheel)],
                             capture_output=True, text=True, timeout=600)
    assert install.returncode == 0, install.stderr[-2000:]
    where = subprocess.run([str(python), "-c", "import recipes, pipeline; print(recipes.__file__); "
                            "print(pipeline.__file__)"], cwd=tmp_path, capture_output=True, text=True)
    assert all(line.startswith(site) for line in where.stdout.split()), where.stdout + where.stderr
    listed = subprocess.run([str(python), "-c", "from pipeline.evaluation.methods import recipe_names; "
                             "print(' '.join(recipe_names()))"], cwd=tmp_path, capture_output=True, text=True)
    assert listed.stdout.split() == list(recipe_names()), listed.stderr[-2000:]
    run = subprocess.run([str(python), "-m", "recipes.meta_sac", "--preset", "smoke", "--logger", "none",
                          "--runs-dir", str(tmp_path / "runs"), "--run-name", "wheel"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-2000:]
    results = json.loads((tmp_path / "runs" / "wheel" / "results.json").read_text())
    assert results["method"] == "Ref+MetaRL" and results["records"]


def test_the_recipes_need_no_path_edits():
    """``recipes`` is a package of the wheel; no recipe edits ``sys.path`` to find the project."""
    assert (ROOT / "recipes" / "__init__.py").is_file()
    for path in sorted((ROOT / "recipes").glob("*.py")):
        text = path.read_text()
        assert "sys.path" not in text and "noqa: E402" not in text, path.name
