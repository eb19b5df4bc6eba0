"""Table V: one policy step per method on this CPU, measured in one run, eager torch, one thread.

A step is what each method computes every 50 Hz step from the state it reads, as its
policy (``pipeline.evaluation.policies``) declares it: the RAG and the actor (joint
residual), the RAG's foot targets, the actor and IK (foothold), the actor alone (NoRef), the
RAG alone (Ref-Only), the RAG and the DT over a full context (DT), the RAG, the adaptation to
the last M transitions and one MPC plan (FADM, GrBAL, ReBAL). A run whose checkpoint is
absent is timed on untrained networks of its config's sizes (and says so). Methods are
interleaved round by round so that load on the shared machine hits all alike; a method slower
than about 10 ms a step gets fewer calls (at least 10 a round) so that the table takes
minutes, not hours.
"""

from __future__ import annotations

import os
import time

import numpy as np
import torch

from pipeline.evaluation.methods import by_label, by_recipe
from pipeline.evaluation.policies import load_policy, untrained_policy
from pipeline.learn.checkpoint import CHECKPOINT_FORMAT
from pipeline.world.gait import ReferenceGait
from pipeline.world.robots import make_robot

TROT = (np.array([1.0, 0.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0, 0.0]))


def _checkpoint(run: dict) -> str | None:
    path = os.path.join(run["path"], "checkpoints", "last.pt")
    return path if os.path.isfile(path) else None


def _step_fn(run: dict):
    config = run["config"]
    robot = make_robot(config.get("robot", "a1"), config.get("urdf"))
    gait = ReferenceGait(robot)
    counter = [0]

    def rag_update():
        counter[0] += 1
        gait.update(TROT[(counter[0] // 10) % 2])

    method = by_recipe().get(config.get("recipe")) or by_label().get(run["method"])
    checkpoint_format = method.checkpoint_format if method else CHECKPOINT_FORMAT
    if checkpoint_format is None:  # Ref-Only: the RAG alone
        def ref_only():
            rag_update()
            return gait.command()
        return ref_only, "RAG"
    # Without its checkpoint (not committed: 166 MB each) a run is timed on untrained networks
    # of its config's sizes: a step's cost does not depend on the weights' values.
    ckpt = _checkpoint(run)
    policy = load_policy(ckpt) if ckpt else untrained_policy(config, checkpoint_format)
    step, what = policy.timed_step(rag_update, gait)
    return step, what if ckpt else f"{what} (untrained, the run's sizes)"


def inference_table(runs: list[dict], *, calls: int = 300, rounds: int = 5) -> dict:
    first = {}
    for run in runs:  # each method's first run, preferring one with a checkpoint
        current = first.get(run["method"])
        if current is None or (_checkpoint(run) and not _checkpoint(current)):
            first[run["method"]] = run
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        built = {method: _step_fn(run) for method, run in first.items()}
        fns = {m: f for m, f in built.items() if f[0] is not None}
        samples = {m: [] for m in fns}
        per_round = {}
        for method, (fn, _) in fns.items():
            start = time.perf_counter()
            for _ in range(3):
                fn()
            one = (time.perf_counter() - start) / 3
            per_round[method] = calls if one < 0.01 else max(10, min(calls, int(calls * 0.01 / one)))
            for _ in range(27 if one < 0.01 else 0):
                fn()
        for _ in range(rounds):
            for method, (fn, _) in fns.items():
                for _ in range(per_round[method]):
                    start = time.perf_counter()
                    fn()
                    samples[method].append(time.perf_counter() - start)
    finally:
        torch.set_num_threads(threads)
    out = {m: {"median_ms": None, "p25_ms": None, "p75_ms": None, "calls": 0, "step": f[1],
               "run": first[m]["name"]} for m, f in built.items() if f[0] is None}
    for method, s in samples.items():
        ms = 1e3 * np.asarray(s)
        out[method] = {"median_ms": float(np.median(ms)), "p25_ms": float(np.percentile(ms, 25)),
                       "p75_ms": float(np.percentile(ms, 75)), "calls": len(ms), "step": fns[method][1],
                       "run": first[method]["name"]}
    return out
