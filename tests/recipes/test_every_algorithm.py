"""Every registered algorithm end to end (slow tier): the smoke run of a recipe that trains with it,
then its checkpoint through ``pipeline.evaluate``, ``pipeline.rollout``, ``pipeline.export`` and the
deploy loop (its joint commands against the torch rollout's, noise and filter off), and
``pipeline.compare`` listing its method. A new algorithm file and its recipe join with no line here."""

import importlib
import json

import numpy as np
import pytest

from pipeline import compare, evaluate, rollout
from pipeline.cli import parse_config
from pipeline.deployment import loop
from pipeline.deployment.export import export
from pipeline.evaluation import episodes
from pipeline.evaluation.methods import methods
from pipeline.evaluation.policies import load_policy
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.algorithms import algorithm_class, algorithms
from pipeline.learn.checkpoint import CheckpointError
from pipeline.world.command_filter import FilterConfig
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import parse_stuck
from pipeline.world.robots import make_robot
from tests.pipeline.deployment.test_export_deploy import _noiseless_episodes

pytestmark = pytest.mark.slow
NAMES = sorted(algorithms())


def _recipe(name: str):
    return next(m for m in methods() if m.loss == name)


@pytest.fixture(scope="module", params=NAMES)
def trained(request, tmp_path_factory):
    method = _recipe(request.param)
    module = importlib.import_module(f"recipes.{method.recipe}")
    root = tmp_path_factory.mktemp(request.param)
    cfg = parse_config(module.Config, module.PRESETS, ["--preset", "smoke", "--runs-dir", str(root / "runs"),
                                                       "--run-name", method.recipe, "--eval-seconds", "0.5"])
    out = module.main(cfg)
    return method, cfg, out, root


def test_the_run_reports_its_method_and_evaluate_reads_its_checkpoint_back(trained):
    method, cfg, out, root = trained
    assert out["results"]["method"] == method.label and out["updates"] > 0
    held = out["results"].get("reference_held_at_FL")  # an oracle's second evaluation, the RAG at FL
    assert (held is not None) == algorithm_class(method.loss).knows_the_fault
    if held is not None:
        assert f"test/{method.label} [FL]" in held["summary"]
    checkpoint = f"{out['run_dir']}/checkpoints/last.pt"
    assert evaluate.main(["--checkpoint", checkpoint, "--seeds", "0", "--out", str(root / "eval")]) == 0
    again = json.loads((root / "eval" / "results.json").read_text())
    assert again["method"] == method.label and again["summary"] == out["results"]["summary"]


def test_rollout_runs_its_policy(trained):
    method, cfg, out, root = trained
    argv = ["--policy", f"{out['run_dir']}/checkpoints/last.pt", "--stuck", "HL_knee=2.1", "--seconds", "0.5",
            "--out", str(root / "rollout")]
    assert rollout.main(argv) == 0
    assert any((root / "rollout").iterdir())


def test_export_and_deploy_act_as_the_torch_policy_or_export_refuses_in_one_line(trained, monkeypatch):
    method, cfg, out, root = trained
    checkpoint = f"{out['run_dir']}/checkpoints/last.pt"
    policy = load_policy(checkpoint)
    if policy.not_exportable:  # the oracle: it reads the true fault
        with pytest.raises(CheckpointError, match=f"it cannot be exported: {policy.not_exportable}"):
            export(checkpoint, str(root / "onnx"))
        assert not (root / "onnx").exists()  # nothing half-written
        return
    deploy = export(checkpoint, str(root / "onnx"))
    assert (deploy["method"], deploy["selection_module"]) == (method.label, cfg.use_context)
    assert deploy["action"]["residual"] == cfg.residual
    _noiseless_episodes(monkeypatch)
    robot, fault, env = make_robot("a1"), parse_stuck(["HL_knee=2.1"]), EnvConfig(episode_seconds=0.5)
    controller = Adaptive(policy.agent, adapt_steps=cfg.adapt_steps, use_context=cfg.use_context)
    torch_data, _ = episodes.run_episode(robot, fault, env, controller=controller, residual=cfg.residual,
                                         residual_bound=cfg.residual_bound)
    data, metrics = loop.run_deploy(loop.OnnxPolicy(str(root / "onnx")), robot, fault, env, noise=False,
                                    filter_config=FilterConfig(enabled=False), interpolation=False)
    steps = min(20, len(data["q_cmd"]), len(torch_data["q_cmd"]))
    assert np.abs(data["q_cmd"][:steps] - data["q_ref"][:steps]).max() > 1e-4  # the actor adds something
    apart = np.flatnonzero(np.abs(data["q_cmd"][:steps] - torch_data["q_cmd"][:steps]).max(1) >= 1e-3)
    # The torch env computes the next step's reference when a step ends, before Algorithm 2
    # switches the leg, so its first command after a switch still follows the old leg; the deploy
    # loop composes at the command. Only that step may differ.
    assert set(apart) <= ({cfg.adapt_steps} if cfg.use_context else set()), apart
    assert ("predicted_leg" in metrics.get("adaptation", {})) == cfg.use_context  # Algorithm 2 or not


def test_compare_lists_its_method(trained):
    method, cfg, out, root = trained
    assert compare.main(["--runs", out["run_dir"], "--out", str(root / "compare")]) == 0
    summary = json.loads((root / "compare" / "comparison.json").read_text())
    assert method.label in summary["methods"]
