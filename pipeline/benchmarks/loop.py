"""``python -m pipeline.bench loop``: the quick preset's training loop with each collector, in one run.

Each case runs ``recipes/meta_sac.py --preset quick`` as its own process (library code never
imports a recipe) for a fixed number of rounds, updates on from the second round at the
preset's ratio (40 gradient steps per 400 frames), and reads the loop's wall time
(``wall_s.train``: collection, updates and the waits between them, worker start included)
from its ``results.json``. The bare-physics rate is the same robot's bare PyBullet + gait
loop on one core (``pipeline.benchmarks.env``), measured in the same invocation.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

from pipeline.benchmarks.env import _bare
from pipeline.world.env_config import EnvConfig

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FRAMES_PER_ROUND = 2 * 4 * 50  # 4 training tasks x (prior + posterior phase) x 50 steps
CASES = (("sync", 1), ("multiprocess", 1), ("multiprocess", 2), ("ray", 1))
"""(collector, workers) in the order they run; ``sync`` is the reference of every ratio."""


def run_case(collector: str, workers: int, rounds: int, *, robot: str = "a1", urdf: str | None = None,
             extra: tuple[str, ...] = ()) -> dict:
    """One recipe run; its frames, updates, phase times and learner threads."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, os.path.join(ROOT, "recipes", "meta_sac.py"), "--preset", "quick",
               "--robot", robot, "--collector", collector, "--num-workers", str(workers),
               "--total-frames", str(FRAMES_PER_ROUND * rounds), "--warmup-frames", str(FRAMES_PER_ROUND),
               "--logger", "none", "--runs-dir", tmp, "--run-name", "bench", "--eval-seeds", "0",
               "--eval-seconds", "0.2", "--checkpoint-every", str(rounds), *extra]
        if urdf:
            cmd += ["--urdf", urdf]
        done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        if done.returncode != 0:
            tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
            raise RuntimeError(f"bench loop case {collector} x{workers} failed: {tail}")
        with open(os.path.join(tmp, "bench", "results.json")) as f:
            out = json.load(f)
    wall = out["wall_s"]
    return {"collector": collector, "num_workers": workers, "learner_threads": out["torch_threads"],
            "frames": out["frames"], "updates": out["updates"], "wall_s": wall,
            "frames_per_s": out["frames"] / wall["train"]}


def bench_loop(robot, *, rounds: int = 30, cases=CASES, urdf: str | None = None,
               bare_steps: int = 500) -> dict:
    bare = max(_bare(robot, EnvConfig(), bare_steps, 1) for _ in range(3))
    rows = [run_case(c, w, rounds, robot=robot.name, urdf=urdf) for c, w in cases]
    reference = next(r for r in rows if r["collector"] == "sync")
    for row in rows:
        row["fraction_of_bare"] = row["frames_per_s"] / bare
        row["wall_vs_sync"] = row["wall_s"]["train"] / reference["wall_s"]["train"]
    best = min(rows, key=lambda r: r["wall_s"]["train"])
    return {"robot": robot.name, "rounds": rounds, "frames_per_round": FRAMES_PER_ROUND,
            "bare_steps_per_s": bare, "cpu_count": os.cpu_count(), "rows": rows,
            "best": f"{best['collector']} x{best['num_workers']}", "best_wall_vs_sync": best["wall_vs_sync"]}


def report(result: dict) -> str:
    lines = [f"quick-preset loop on {result['robot']}, {result['rounds']} rounds of "
             f"{result['frames_per_round']} frames; bare physics {result['bare_steps_per_s']:.0f} steps/s "
             f"on one core ({result['cpu_count']} cores here)"]
    for r in result["rows"]:
        lines.append(f"  {r['collector']:>12} x{r['num_workers']}  learner threads {r['learner_threads']}  "
                     f"{r['frames_per_s']:6.1f} frames/s ({r['fraction_of_bare']:.2f} of bare)  loop "
                     f"{r['wall_s']['train']:6.1f} s  = {r['wall_vs_sync']:.2f}x sync  "
                     f"(learner waiting {r['wall_s'].get('collect', 0):.1f} s, updating "
                     f"{r['wall_s'].get('update', 0):.1f} s)")
    lines.append(f"best: {result['best']} at {result['best_wall_vs_sync']:.2f}x of sync's wall time "
                 f"(target <= 0.75)")
    return "\n".join(lines)
