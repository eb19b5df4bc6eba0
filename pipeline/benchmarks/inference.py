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
PAPER_MPC_STEP_MS = {"fadm": 87.5, "grbal": 196.8, "rebal": 180.4}
"""The paper's model-based baselines, Table V."""
_MPC_COMMON = dict(history=16, residual_bound=0.15, speed=0.5, inner_lr=0.01, gru_hidden=128,
                   rollout_weight=0.0, members=1, plan_iterations=1, top_k=1)
MPC_SIZES = {
    "grbal": {"quick": dict(hidden=(256, 256), horizon=8, candidates=200),
              "paper": dict(hidden=(512, 512), horizon=10, candidates=1000)},
    "rebal": {"quick": dict(hidden=(256, 256), horizon=8, candidates=200),
              "paper": dict(hidden=(512, 512), horizon=10, candidates=1000)},
    "fadm": {"quick": dict(hidden=(256, 256), horizon=8, candidates=64, members=3, plan_iterations=3,
                           top_k=8),
             "paper": dict(hidden=(512, 512), horizon=10, candidates=500, members=5, plan_iterations=5,
                           top_k=50)},
}
"""recipes/grbal.py's, rebal.py's and fadm.py's quick and paper presets (a test keeps them
equal; library code does not import recipes)."""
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
    cases.update(_mpc_cases(rag))
    samples = {k: [] for k in cases}
    per_round = {}
    for name, fn in cases.items():
        start = time.perf_counter()
        fn()
        one = time.perf_counter() - start
        # An MPC step takes 10-1000 ms: about 0.5 s of calls per round, at least 2.
        per_round[name] = calls if one < 0.005 else max(2, min(calls, int(0.5 / one)))
        for _ in range(49 if one < 0.005 else 1):
            fn()  # warm-up
    for _ in range(rounds):
        for name, fn in cases.items():
            for _ in range(per_round[name]):
                start = time.perf_counter()
                fn()
                samples[name].append(time.perf_counter() - start)
    out = {name: _stats(s) for name, s in samples.items()}
    onnx, eager = out["onnx_step"]["median_ms"], out["torch_step"]["median_ms"]
    return {**out, "context_steps": context_steps, "paper_step_ms": PAPER_STEP_MS,
            "dt_context": dt.context, "paper_dt_step_ms": PAPER_DT_STEP_MS,
            "paper_mpc_step_ms": PAPER_MPC_STEP_MS,
            "speedup_vs_paper": PAPER_STEP_MS / onnx, "onnx_vs_torch": onnx / eager,
            "actor_hidden": list(agent.config.actor_hidden)}


def _mpc_cases(rag) -> dict:
    """One MPC step of each model-based baseline at its quick and paper sizes (untrained
    weights: the time does not depend on them): the RAG, adapting to 16 transitions, one plan."""
    from pipeline.learn.mbrl.runs import learner_from_config, mpc_step

    cases = {}
    for method, presets in MPC_SIZES.items():
        for preset, sizes in presets.items():
            torch.manual_seed(0)
            config = {**_MPC_COMMON, "learner": method, **sizes}
            plan = mpc_step(learner_from_config(config).eval(), config)
            cases[f"mpc_{method}_{preset}"] = lambda plan=plan: rag() + plan()
    return cases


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
    for method, presets in MPC_SIZES.items():
        for preset, sizes in presets.items():
            r = result[f"mpc_{method}_{preset}"]
            plan = (f"{sizes['candidates']}x{sizes.get('plan_iterations', 1)} sequences of "
                    f"{sizes['horizon']} steps, model {'x'.join(map(str, sizes['hidden']))}")
            lines.append(f"  {method} {preset:5s} MPC step ({plan}): median {r['median_ms']:.1f} ms "
                         f"({r['calls']} calls) against the paper's {PAPER_MPC_STEP_MS[method]} ms")
    return "\n".join(lines)
