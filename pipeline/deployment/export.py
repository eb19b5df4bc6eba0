"""ONNX export of a checkpoint: the encoder, recognizer and deterministic actor graphs, their parity
against torch measured at export, and ``deploy.json`` (what a controller needs besides the
graphs). Written under temporary names and renamed, ``deploy.json`` last."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tempfile
import warnings

import numpy as np
import onnxruntime as ort
import torch
from torch import nn

from pipeline.deployment.loop import FORMAT, session
from pipeline.evaluation.records import project_relative
from pipeline.learn.buffers import transition_dim
from pipeline.learn.tasks import heading
from pipeline.world import keys
from pipeline.world.command import ACTION_MEANINGS
from pipeline.world.command_filter import FilterConfig
from pipeline.world.errors import BadInput
from pipeline.world.gait import GaitParams
from pipeline.world.noise import TABLE_III_STD
from pipeline.world.robots import JOINT_NAMES, LEGS

OPSET = 17
PARITY_TOL = 1e-5
GRAPHS = {
    "encoder": {"file": "encoder.onnx", "inputs": ["context"], "outputs": ["z_loc", "z_var"]},
    "recognizer": {"file": "recognizer.onnx", "inputs": ["z"], "outputs": ["leg_probs"]},
    "actor": {"file": "actor.onnx", "inputs": ["observation", "z"], "outputs": ["action"]},
}


class _RecognizerProbs(nn.Module):
    def __init__(self, recognizer: nn.Module):
        super().__init__()
        self.recognizer = recognizer

    def forward(self, z):
        return torch.softmax(self.recognizer(z), -1)


def graph_modules(agent) -> dict[str, nn.Module]:
    """The eager torch modules each graph is exported from (also the parity reference)."""
    return {"encoder": agent.encoder, "recognizer": _RecognizerProbs(agent.recognizer),
            "actor": agent.deterministic_actor()}


def example_inputs(agent, batch: int = 3, context: int = 7, seed: int = 0) -> dict[str, tuple]:
    g = torch.Generator().manual_seed(seed)
    z = agent.config.latent_dim
    return {"encoder": (torch.randn(context, transition_dim(), generator=g),),
            "recognizer": (torch.randn(batch, z, generator=g),),
            "actor": (torch.randn(batch, keys.STATE_DIM, generator=g), torch.randn(batch, z, generator=g))}


def parity(modules: dict[str, nn.Module], sessions: dict[str, ort.InferenceSession],
           inputs: dict[str, tuple]) -> dict[str, float]:
    """Max |onnxruntime - eager torch| per graph over ``inputs``."""
    out = {}
    for name, module in modules.items():
        with torch.no_grad():
            ref = module(*inputs[name])
        ref = ref if isinstance(ref, tuple) else (ref,)
        feed = {k: v.numpy() for k, v in zip(GRAPHS[name]["inputs"], inputs[name])}
        got = sessions[name].run(GRAPHS[name]["outputs"], feed)
        out[name] = max(float(np.abs(g - r.numpy()).max()) for g, r in zip(got, ref))
    return out


def _publish(tmp: str, path: str) -> None:
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes 0600 files; the outputs are for everyone
    os.replace(tmp, path)


def _export(module: nn.Module, args: tuple, path: str, name: str) -> None:
    spec = GRAPHS[name]
    dynamic = {"context": {0: "context_length"}} if name == "encoder" else {
        k: {0: "batch"} for k in spec["inputs"] + spec["outputs"]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the TorchScript exporter's deprecation notice
        # dynamo=False: the TorchScript exporter covers these MLPs and needs no onnxscript.
        torch.onnx.export(module, args, path, input_names=spec["inputs"], output_names=spec["outputs"],
                          dynamic_axes=dynamic, opset_version=OPSET, dynamo=False)


def deploy_config(agent, robot, run_config: dict, checkpoint: str) -> dict:
    bound = float(run_config["residual_bound"])
    residual = run_config.get("residual", "joint")
    if residual not in ACTION_MEANINGS:
        raise BadInput(f"checkpoint {checkpoint} acts as residual {residual!r}, which the deploy loop cannot "
                       f"compose; valid: {', '.join(ACTION_MEANINGS)}")
    meaning = ACTION_MEANINGS[residual]
    return {
        "format": FORMAT, "opset": OPSET, "torch": torch.__version__, "onnxruntime": ort.__version__,
        "checkpoint": project_relative(checkpoint), "run": run_config.get("run_name"),
        "method": run_config.get("method"),
        "robot": robot.name,
        "joint_names": list(JOINT_NAMES),
        "joint_convention": ("paper: standing at ab 0, hip -0.9, knee 1.8 rad; "
                             "URDF angle = joint_sign * paper angle"),
        "joint_sign": [float(v) for v in robot.joint_sign],
        "standing_pose": [float(v) for v in robot.standing_pose],
        "joint_lower": [float(v) for v in robot.joint_lower],
        "joint_upper": [float(v) for v in robot.joint_upper],
        "action": {"residual": meaning.name, "kind": meaning.description, "unit": meaning.unit,
                   "bound": bound},
        # Without one (the SAC baselines, REDQ) the deploy loop keeps z = 0 and reference leg FL,
        # as their evaluation does: an untrained recognizer must never switch the RAG's leg.
        "selection_module": bool(run_config.get("use_context", True)),
        "kp": float(robot.kp), "kd": float(robot.kd),
        "torque_limit": [float(v) for v in np.broadcast_to(robot.torque_limit, (12,))],
        "control_hz": 50.0, "sim_hz": 1000.0,
        "filter": {"type": "butterworth low-pass on the residual, causal",
                   **dataclasses.asdict(FilterConfig())},
        "interpolation": "linear from the previous command to the new one over the motor substeps",
        "observation_layout": [[k, n] for k, n in keys.STATE_LAYOUT],
        "observation_noise_std": dict(TABLE_III_STD),
        "context_layout": [["observation", keys.STATE_DIM], ["action", 12], ["reward", 1],
                           ["next_observation", keys.STATE_DIM]],
        "latent_dim": int(agent.config.latent_dim), "adapt_steps": int(run_config["adapt_steps"]),
        "legs": list(LEGS), "initial_reference_leg": "FL",
        "speed": float(run_config["speed"]),
        "heading": float(heading(run_config.get("experiment", "forward"))),
        "gait": dataclasses.asdict(GaitParams()),
        "graphs": GRAPHS,
    }


def export(checkpoint: str, out: str, *, urdf: str | None = None) -> dict:
    """Write the graphs and ``deploy.json`` into ``out``; returns the deploy config."""
    from pipeline.evaluation.policies import load_policy, require_exportable

    policy = load_policy(checkpoint, urdf=urdf)
    require_exportable(policy, checkpoint)
    agent, robot, spec = policy.agent, policy.robot, policy.spec
    agent.eval()
    if os.path.exists(out) and not os.path.isdir(out):
        raise BadInput(f"--out {out} exists and is not a directory")
    os.makedirs(out, exist_ok=True)
    config = deploy_config(agent, robot, spec.config, checkpoint)
    modules, inputs = graph_modules(agent), example_inputs(agent)
    staged = {}
    for name, module in modules.items():
        fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{name}.", suffix=".onnx")
        os.close(fd)
        _export(module, inputs[name], tmp, name)
        staged[name] = tmp
    sessions = {name: session(path) for name, path in staged.items()}
    diff = parity(modules, sessions, example_inputs(agent, batch=5, context=50, seed=1))
    worst = max(diff.values())
    if worst > PARITY_TOL:
        for tmp in staged.values():
            os.remove(tmp)
        raise BadInput(f"onnxruntime differs from torch by {worst:.2e} (> {PARITY_TOL:g}); nothing written")
    config["parity_max_abs_diff"] = diff
    for name, tmp in staged.items():
        with open(tmp, "rb") as f:
            config["graphs"][name] = {**GRAPHS[name], "sha256": hashlib.sha256(f.read()).hexdigest()}
        _publish(tmp, os.path.join(out, GRAPHS[name]["file"]))
    fd, tmp = tempfile.mkstemp(dir=out, prefix=".deploy.", suffix=".json")
    with os.fdopen(fd, "w") as f:
        json.dump(config, f, indent=2)
    _publish(tmp, os.path.join(out, "deploy.json"))
    return config
