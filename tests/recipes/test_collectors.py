"""The recipe with worker collectors: bad settings (fast tier); end to end, resumed, on Ray, and what
happens when a process dies (slow tier). Workers against sync rounds: tests/pipeline/learn/test_workers.py."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from tests.conftest import run_cli
from tests.recipes.test_meta_sac_recipe import _recipe, _run

ROOT = Path(__file__).resolve().parents[2]
RECIPE = ROOT / "recipes" / "meta_sac.py"


@pytest.mark.parametrize("args, expected", [
    (["--collector", "threads"], "unknown collector 'threads'; valid choices: sync, multiprocess, ray"),
    (["--collector", "multiprocess", "--num-workers", "0"], "num-workers 0 is out of range"),
    (["--collector", "multiprocess", "--num-workers", "3"], "valid num-workers: 1, 2, 4"),
    (["--collector", "multiprocess", "--prior-reference", "FL"],
     "--collector sync with --prior-reference FL"),
    (["--collector", "sync", "--latent-draw", "step"],
     "--collector multiprocess or ray with --latent-draw step"),
    (["--latent-draw", "episode"], "unknown latent_draw 'episode'; valid choices: phase, step"),
    (["--context-phases", "posterior"], "unknown context_phases 'posterior'; valid choices: both, prior"),
])
def test_bad_collector_settings_get_one_error_line(tmp_path, args, expected, monkeypatch, capsys):
    code, _, err = run_cli(_recipe().cli, ["--preset", "smoke", "--runs-dir", str(tmp_path), *args],
                           monkeypatch, capsys)
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], err
    assert not any(tmp_path.iterdir())  # nothing half-written


@pytest.mark.slow
def test_multiprocess_run_then_resume_with_the_same_counters(tmp_path):
    half = _run(tmp_path, "mp", "--collector", "multiprocess", "--num-workers", "2", "--total-frames", "240")
    assert half["frames"] == 240 and half["updates"] > 0
    assert all(math.isfinite(v) for v in half["first_losses"].values())
    checkpoint = Path(half["run_dir"]) / "checkpoints" / "last.pt"
    saved = torch.load(checkpoint, weights_only=False)
    assert (saved["frames"], saved["updates"]) == (half["frames"], half["updates"])
    full = _run(tmp_path, "mp", "--collector", "multiprocess", "--num-workers", "2",
                "--resume", str(checkpoint))
    assert full["frames"] == 480 and full["updates"] > half["updates"]


@pytest.mark.slow
def test_ray_smoke_run_on_a_local_instance(tmp_path):
    import ray  # noqa: F401  (the ray extra: make test installs it; a missing one fails)
    run = _run(tmp_path, "ray", "--collector", "ray", "--num-workers", "1")
    assert run["frames"] == 480 and run["updates"] > 0  # transitions arrived and were learned from
    assert all(math.isfinite(v) for v in run["first_losses"].values())


def _children(pid: int) -> list[int]:
    done = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(p) for p in done.stdout.split()]


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _start_long_run(tmp_path, *extra: str, children: int = 2):
    """A long smoke run with two collection workers; ``children``: the spawned processes to expect
    (3 with eq. 17's contexts in the background process, the default)."""
    cmd = [sys.executable, str(RECIPE), "--preset", "smoke", "--collector", "multiprocess",
           "--num-workers", "2", "--total-frames", "400000", "--runs-dir", str(tmp_path),
           "--run-name", "long", *extra]
    # stderr to a file, not a pipe: a pipe's reader waits for every inheriting child to close it
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=open(tmp_path / "stderr.txt", "w"))
    checkpoint = tmp_path / "long" / "checkpoints" / "last.pt"
    deadline = time.time() + 120
    while not checkpoint.exists():
        assert proc.poll() is None and time.time() < deadline, "the run ended or never checkpointed"
        time.sleep(0.5)
    workers = [p for p in _children(proc.pid) if "spawn_main" in _cmdline(p)]
    assert len(workers) == children, [_cmdline(p) for p in _children(proc.pid)]
    return proc, workers, checkpoint


def _gone(pids, within: float) -> bool:
    deadline = time.time() + within
    while time.time() < deadline:
        if not any(Path(f"/proc/{p}").exists() and "spawn_main" in _cmdline(p) for p in pids):
            return True
        time.sleep(0.2)
    return False


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_dead_worker_ends_the_run_with_one_line_and_a_fresh_checkpoint(tmp_path):
    # the contexts in the learner: the only spawned children are the two collection workers
    proc, workers, checkpoint = _start_long_run(tmp_path, "--adaptation-contexts-where", "learner")
    os.kill(workers[0], signal.SIGKILL)
    try:
        proc.wait(timeout=60)  # never a hang
    finally:
        proc.kill()
    err = (tmp_path / "stderr.txt").read_text()
    assert proc.returncode == 1
    last = err.strip().splitlines()[-1]
    assert last.startswith("error: multiprocess collection worker") and "died" in last and "--resume" in last
    assert "Traceback" not in err
    assert torch.load(checkpoint, weights_only=False)["frames"] > 0
    assert _gone(workers, within=10)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_kill_9_of_the_recipe_leaves_no_worker_behind(tmp_path):
    proc, workers, _ = _start_long_run(tmp_path, children=3)  # the background process too
    proc.kill()
    proc.wait(timeout=10)
    assert _gone(workers, within=10)
