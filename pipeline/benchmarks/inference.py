"""``python -m pipeline.bench inference``: latency of one 50 Hz control step, ONNX vs eager torch.

One control step is what the deploy loop does every 20 ms before the motors: the
RAG's update and reference (numpy), then the actor on (observation, z). The
adaptation pass is Algorithm 2's one-off: encoder over the context, then the
recognizer. Both runtimes get one thread (a robot's control loop owns one core),
the same inputs and interleaved rounds; every call is timed on its own.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
import time

import numpy as np
import torch

from modules.decision_transformer import DTPolicy
from pipeline.deployment.export import export
from pipeline.deployment.loop import OnnxPolicy
from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.buffers import transition_dim
from pipeline.learn.checkpoint import save_checkpoint
from pipeline.learn.runspec import agent_from_checkpoint
from pipeline.world.gait import ReferenceGait

PAPER_STEP_MS = 0.6
"""The paper's policy inference time per step (section IV-F, Table V)."""
PAPER_DT_STEP_MS = 1.0
"""The paper's Decision Transformer, Table V."""
NETWORKS = {
    "quick": dict(actor_hidden=(256, 256), critic_hidden=(256, 256)),  # the make-train preset
    "paper": {},  # Table II: [300, 300, 300]
}


def _stats(samples: list[float]) -> dict:
    ms = 1e3 * np.asarray(samples)
    return {"median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)), "calls": len(ms)}


def _agent_and_export(tmp: str, checkpoint: str | None, networks: str):
    path = checkpoint
    if path is None:
        torch.manual_seed(0)
        agent = Agent(AgentConfig(residual_bound=0.15, **NETWORKS[networks]))
        config = {"robot": "a1", "experiment": "forward", "adapt_steps": 50, "residual_bound": 0.15,
                  "speed": 0.5, **dataclasses.asdict(agent.config)}
        path = os.path.join(tmp, "untrained.pt")
        save_checkpoint(path, {"config": config, "agent": agent.state_dict()})
    agent, robot, _ = agent_from_checkpoint(path)
    export(path, os.path.join(tmp, "onnx"))
    return agent, robot, OnnxPolicy(os.path.join(tmp, "onnx"))


def bench_inference(*, checkpoint: str | None = None, networks: str = "quick", calls: int = 500,
                    rounds: int = 5, context_steps: int = 50) -> dict:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            agent, robot, policy = _agent_and_export(tmp, checkpoint, networks)
            return _measure(agent, robot, policy, calls, rounds, context_steps) | {
                "networks": "checkpoint" if checkpoint else networks, "checkpoint": checkpoint}
    finally:
        torch.set_num_threads(threads)


def _measure(agent, robot, policy, calls, rounds, context_steps) -> dict:
    rng = np.random.default_rng(0)
    obs = rng.standard_normal(37).astype(np.float32)
    z = rng.standard_normal(agent.config.latent_dim).astype(np.float32)
    context = rng.standard_normal((context_steps, transition_dim())).astype(np.float32)
    trot = [np.array([1.0, 0.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0, 0.0])]
    actor = agent.deterministic_actor().eval()
    gait = ReferenceGait(robot)
    step_no = [0]

    def rag():
        step_no[0] += 1
        gait.update(trot[(step_no[0] // 10) % 2])
        return gait.command()

    def onnx_step():
        return rag() + policy.act(obs, z)

    def torch_step():
        with torch.inference_mode():
            a = actor(torch.from_numpy(obs)[None], torch.from_numpy(z)[None])[0].numpy()
        return rag() + a

    def onnx_adapt():
        loc, _ = policy.posterior(context)
        return policy.leg_probs(loc)

    def torch_adapt():
        with torch.inference_mode():
            loc, _ = agent.encoder(torch.from_numpy(context))
            return torch.softmax(agent.recognizer(loc), -1).numpy()

    # The DT baseline at recipes/decision_transformer.py's quick sizes (the weights do not
    # change the time): the RAG, then the transformer over a full context of K steps.
    torch.manual_seed(0)
    dt = DTPolicy(37, 12, bound=0.15, return_scale=100.0).eval()
    window = (torch.zeros(1, dt.context, 37), torch.zeros(1, dt.context, 12), torch.zeros(1, dt.context, 1))

    def torch_dt_step():
        with torch.inference_mode():
            a = dt(*window)[0, -1].numpy()
        return rag() + a

    cases = {"rag_only": rag, "onnx_step": onnx_step, "torch_step": torch_step,
             "onnx_adapt": onnx_adapt, "torch_adapt": torch_adapt, "torch_dt_step": torch_dt_step}
    samples = {k: [] for k in cases}
    for fn in cases.values():
        for _ in range(50):
            fn()  # warm-up
    for _ in range(rounds):
        for name, fn in cases.items():
            for _ in range(calls):
                start = time.perf_counter()
                fn()
                samples[name].append(time.perf_counter() - start)
    out = {name: _stats(s) for name, s in samples.items()}
    onnx, eager = out["onnx_step"]["median_ms"], out["torch_step"]["median_ms"]
    return {**out, "context_steps": context_steps, "paper_step_ms": PAPER_STEP_MS,
            "dt_context": dt.context, "paper_dt_step_ms": PAPER_DT_STEP_MS,
            "speedup_vs_paper": PAPER_STEP_MS / onnx, "onnx_vs_torch": onnx / eager,
            "actor_hidden": list(agent.config.actor_hidden)}


def report(result: dict) -> str:
    lines = [f"one 50 Hz control step (RAG + actor {result['actor_hidden']}), "
             f"{result['onnx_step']['calls']} calls per case, one thread:"]
    ctx = f"({result['context_steps']} steps)"
    for name, label in (("rag_only", "RAG alone"), ("onnx_step", "RAG + onnxruntime actor"),
                        ("torch_step", "RAG + eager torch actor"),
                        ("onnx_adapt", f"encoder + recognizer, onnxruntime {ctx}"),
                        ("torch_adapt", f"encoder + recognizer, eager torch {ctx}"),
                        ("torch_dt_step", f"RAG + DT over {result['dt_context']} steps, eager torch")):
        r = result[name]
        lines.append(f"  {label:48s} median {r['median_ms']:.3f} ms  p99 {r['p99_ms']:.3f} ms")
    lines.append(f"ONNX step vs the paper's {result['paper_step_ms']} ms: {result['speedup_vs_paper']:.1f}x "
                 f"faster (target >= 5x); ONNX / torch = {result['onnx_vs_torch']:.2f} (target <= 1)")
    lines.append(f"DT step {result['torch_dt_step']['median_ms']:.3f} ms against the paper's "
                 f"{result['paper_dt_step_ms']} ms")
    return "\n".join(lines)
