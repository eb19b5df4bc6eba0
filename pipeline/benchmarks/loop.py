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
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

from pipeline.benchmarks.env import _bare
from pipeline.world.env_config import EnvConfig

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FRAMES_PER_ROUND = 2 * 4 * 50  # 4 training tasks x (prior + posterior phase) x 50 steps

@dataclass(frozen=True)
class Case:
    """One loop run: its collector and workers, flags beside the preset's, environment variables."""

    name: str
    collector: str
    workers: int = 1
    flags: tuple[str, ...] = ()
    env: tuple[tuple[str, str], ...] = ()


PASSIVE = (("OMP_WAIT_POLICY", "PASSIVE"),)
"""OpenMP's idle threads sleep at once instead of spinning (GNU OpenMP spins for a while first)."""
CASES = (
    Case("sync", "sync"),
    Case("mp fixed 1 thread", "multiprocess", flags=("--thread-schedule", "fixed", "--torch-threads", "1")),
    Case("mp fixed 2 threads", "multiprocess", flags=("--thread-schedule", "fixed", "--torch-threads", "2")),
    Case("mp fixed 2 threads passive", "multiprocess",
         flags=("--thread-schedule", "fixed", "--torch-threads", "2"), env=PASSIVE),
    Case("mp idle_core", "multiprocess", flags=("--thread-schedule", "idle_core")),
    Case("mp idle_core passive", "multiprocess", flags=("--thread-schedule", "idle_core"), env=PASSIVE),
    Case("mp x2", "multiprocess", workers=2),
    Case("ray", "ray"),
)
"""In the order they run; ``sync`` is the reference of every ratio. The multiprocess cases with one
worker are the candidates for the learner's threads (``pipeline.learn.threads``)."""


def run_case(collector: str, workers: int, rounds: int, *, robot: str = "a1", urdf: str | None = None,
             extra: tuple[str, ...] = (), env: tuple[tuple[str, str], ...] = ()) -> dict:
    """One recipe run; its frames, updates, phase times and learner threads."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, os.path.join(ROOT, "recipes", "meta_sac.py"), "--preset", "quick",
               "--robot", robot, "--collector", collector, "--num-workers", str(workers),
               "--total-frames", str(FRAMES_PER_ROUND * rounds), "--warmup-frames", str(FRAMES_PER_ROUND),
               "--logger", "none", "--runs-dir", tmp, "--run-name", "bench", "--eval-seeds", "0",
               "--eval-seconds", "0.2", "--checkpoint-every", str(rounds), *extra]
        if urdf:
            cmd += ["--urdf", urdf]
        before, start = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env={**os.environ, **dict(env)})
        whole_s, after = time.perf_counter() - start, resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
            raise RuntimeError(f"bench loop case {collector} x{workers} failed: {tail}")
        with open(os.path.join(tmp, "bench", "results.json")) as f:
            out = json.load(f)
    wall = out["wall_s"]
    # CPU seconds of the run and its workers (reaped children count into their parent's): how
    # many of the cores it kept busy over its whole time, start and evaluation included.
    cpu_s = sum(getattr(after, f) - getattr(before, f) for f in ("ru_utime", "ru_stime"))
    return {"collector": collector, "num_workers": workers, "learner_threads": out["torch_threads"],
            "whole_s": whole_s, "cpu_s": cpu_s, "cores_busy": cpu_s / whole_s,
            "frames": out["frames"], "updates": out["updates"], "wall_s": wall,
            "frames_per_s": out["frames"] / wall["train"]}


def bench_loop(robot, *, rounds: int = 30, cases=CASES, urdf: str | None = None,
               bare_steps: int = 500) -> dict:
    bare = max(_bare(robot, EnvConfig(), bare_steps, 1) for _ in range(3))
    rows = []
    for case in cases:
        row = run_case(case.collector, case.workers, rounds, robot=robot.name, urdf=urdf, extra=case.flags,
                       env=case.env)
        rows.append({"case": case.name, "flags": list(case.flags), "env": dict(case.env), **row})
    reference = next(r for r in rows if r["collector"] == "sync")
    for row in rows:
        row["fraction_of_bare"] = row["frames_per_s"] / bare
        row["wall_vs_sync"] = row["wall_s"]["train"] / reference["wall_s"]["train"]
    best = min(rows, key=lambda r: r["wall_s"]["train"])
    return {"robot": robot.name, "rounds": rounds, "frames_per_round": FRAMES_PER_ROUND,
            "bare_steps_per_s": bare, "cpu_count": os.cpu_count(), "rows": rows,
            "best": best["case"], "best_wall_vs_sync": best["wall_vs_sync"]}


def report(result: dict) -> str:
    lines = [f"quick-preset loop on {result['robot']}, {result['rounds']} rounds of "
             f"{result['frames_per_round']} frames; bare physics {result['bare_steps_per_s']:.0f} steps/s "
             f"on one core ({result['cpu_count']} cores here)"]
    for r in result["rows"]:
        wall = r["wall_s"]
        contexts = wall.get("adaptation_contexts", 0) + wall.get("adaptation_contexts_wait", 0)
        lines.append(f"  {r['case']:>27}  learner threads {r['learner_threads']}  cores busy "
                     f"{r['cores_busy']:.2f}  {r['frames_per_s']:6.1f} frames/s ({r['fraction_of_bare']:.2f} "
                     f"of bare)  loop {wall['train']:6.1f} s = {r['wall_vs_sync']:.2f}x sync  (learner "
                     f"waiting {wall.get('collect', 0):.1f} s, updating {wall.get('update', 0):.1f} s, "
                     f"adaptation contexts {contexts:.1f} s)")
    lines.append(f"best: {result['best']} at {result['best_wall_vs_sync']:.2f}x of sync's wall time "
                 f"(target <= 0.6)")
    return "\n".join(lines)
