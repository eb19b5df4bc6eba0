"""Table V: one policy step per method on this CPU, measured in one run, eager torch, one thread.

A step is what each method computes every 50 Hz step from the state it reads: the
RAG and the actor (joint residual), the RAG's foot targets, the actor and IK
(foothold), the actor alone (NoRef), the RAG alone (Ref-Only), the RAG and the DT over a
full context (DT), the RAG, the adaptation to the last M transitions and one MPC plan
(FADM, GrBAL, ReBAL). A run whose checkpoint is absent is timed on untrained networks of
its config's sizes (and says so). Methods are interleaved round by round so that load on the shared
machine hits all alike; a method slower than about 10 ms a step gets fewer calls (at least
10 a round) so that the table takes minutes, not hours.
"""

from __future__ import annotations

import os
import time

import numpy as np
import torch

from pipeline.world.command import compose_command, compose_foothold
from pipeline.world.gait import ReferenceGait
from pipeline.world.robots import make_robot

TROT = (np.array([1.0, 0.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0, 0.0]))


def _checkpoint(run: dict) -> str | None:
    path = os.path.join(run["path"], "checkpoints", "last.pt")
    return path if os.path.isfile(path) else None


def _dt_step(checkpoint: str | None, config: dict, rag_update, gait, bound: float):
    """The DT's step: the RAG, then the transformer over a full context of K steps."""
    from pipeline.learn.dt_controller import dt_from_checkpoint, dt_policy

    policy = dt_from_checkpoint(checkpoint)[0] if checkpoint else dt_policy(config).eval()
    k = config["context"]
    window = (torch.zeros(1, k, 37), torch.zeros(1, k, 12), torch.zeros(1, k, 1))

    def step():
        rag_update()
        with torch.inference_mode():
            action = policy(*window)[0, -1].numpy()
        return compose_command(gait.command(), action, bound)
    return step, f"RAG + DT over a context of {k} steps"


def _mpc_step(checkpoint: str | None, config: dict, rag_update, gait, bound: float):
    """A model-based method's step: the RAG, adapting to a full history of M transitions,
    one plan over the run's candidates and horizon."""
    from pipeline.learn.mbrl.runs import learner_from_config, mpc_step, mpc_step_from_checkpoint

    plan = (mpc_step_from_checkpoint(checkpoint)[0] if checkpoint
            else mpc_step(learner_from_config(config).eval(), config))

    def step():
        rag_update()
        return compose_command(gait.command(), plan(), bound)
    what = "MPC by CEM" if config["plan_iterations"] > 1 else "MPC by random shooting"
    sequences = f"{config['candidates']}x{config['plan_iterations']} sequences of {config['horizon']} steps"
    return step, f"RAG + adapt to {config['history']} steps + {what} ({sequences})"


def _step_fn(run: dict):
    config = run["config"]
    robot = make_robot(config.get("robot", "a1"), config.get("urdf"))
    gait = ReferenceGait(robot)
    counter = [0]

    def rag_update():
        counter[0] += 1
        gait.update(TROT[(counter[0] // 10) % 2])

    if run["method"] == "Ref-Only":
        def ref_only():
            rag_update()
            return gait.command()
        return ref_only, "RAG"
    # Without its checkpoint (not committed: 166 MB each) a run is timed on untrained networks
    # of its config's sizes: a step's cost does not depend on the weights' values.
    ckpt = _checkpoint(run)
    step, what = _learned_step(ckpt, config, robot, rag_update, gait)
    return step, what if ckpt else f"{what} (untrained, the run's sizes)"


def _learned_step(ckpt: str | None, config: dict, robot, rag_update, gait):
    from pipeline.learn.agent import Agent
    from pipeline.learn.runspec import RunSpec, agent_from_checkpoint

    bound = float(config["residual_bound"])
    if config.get("recipe") == "decision_transformer":
        return _dt_step(ckpt, config, rag_update, gait, bound)
    if config.get("learner") in ("fadm", "grbal", "rebal"):
        return _mpc_step(ckpt, config, rag_update, gait, bound)
    agent = agent_from_checkpoint(ckpt)[0] if ckpt else Agent(RunSpec(config).agent_config())
    actor = agent.deterministic_actor().eval()
    obs, z = torch.zeros(1, 37), torch.zeros(1, agent.config.latent_dim)
    residual = config.get("residual", "joint")

    def act():
        with torch.inference_mode():
            return actor(obs, z)[0].numpy()

    if residual == "standing":
        return (lambda: compose_command(robot.standing_pose, act(), bound)), "actor"
    if residual == "foothold":
        def foothold():
            rag_update()
            return compose_foothold(gait.foot_targets(), act().reshape(4, 3), bound, robot)
        return foothold, "RAG feet + actor + IK"

    def joint():
        rag_update()
        return compose_command(gait.command(), act(), bound)
    return joint, "RAG + actor"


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
