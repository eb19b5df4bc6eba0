"""Ref+RMA end to end (slow tier): phase 1 (the oracle teacher) and phase 2 at the smoke preset, then
its checkpoint through ``pipeline.evaluate``, ``pipeline.export`` and the deploy loop, which must act
as its torch rollout does, and a second run from the first's teacher (``--teacher``)."""

import json

import numpy as np
import pytest
import torch

from pipeline import evaluate
from pipeline.cli import parse_config
from pipeline.deployment import loop
from pipeline.deployment.export import export
from pipeline.evaluation import episodes
from pipeline.evaluation.policies import load_policy
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.checkpoint import load_checkpoint
from pipeline.world.command_filter import FilterConfig
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import parse_stuck
from pipeline.world.robots import make_robot
from recipes import rma
from tests.pipeline.deployment.test_export_deploy import _noiseless_episodes

pytestmark = pytest.mark.slow
ARGV = ["--preset", "smoke", "--eval-seconds", "0.5"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("rma")
    argv = [*ARGV, "--runs-dir", str(root / "runs"), "--run-name", "rma"]
    cfg = parse_config(rma.Config, rma.PRESETS, argv)
    return cfg, rma.main(cfg), root


def test_both_phases_run_and_the_student_is_a_context_policy_of_the_teachers_actor(trained):
    cfg, out, root = trained
    results, run = out["results"], root / "runs" / "rma"
    assert results["method"] == "Ref+RMA" and results["teacher"]["frames"] == cfg.total_frames
    assert (run / "teacher" / "results.json").is_file()  # phase 1, a Ref+Oracle run of its own
    assert json.loads((run / "teacher" / "results.json").read_text())["method"] == "Ref+Oracle"
    assert results["frames"] == cfg.total_frames + results["student"]["frames"]
    student = load_checkpoint(str(run / "checkpoints" / "last.pt"))
    teacher = load_checkpoint(str(run / "teacher" / "checkpoints" / "last.pt"))
    assert student["config"]["use_context"] and student["config"]["latent_source"] == "context"
    actor = [k for k in student["agent"] if k.startswith("actor.")]
    assert actor and all(torch.equal(student["agent"][k], teacher["agent"][k]) for k in actor)
    assert not any(k.startswith("extrinsics.") for k in student["agent"])
    assert evaluate.main(["--checkpoint", str(run / "checkpoints" / "last.pt"), "--seeds", "0",
                          "--out", str(root / "eval")]) == 0
    again = json.loads((root / "eval" / "results.json").read_text())
    assert again["method"] == "Ref+RMA" and again["summary"] == results["summary"]


def test_export_and_deploy_act_as_its_torch_rollout(trained, monkeypatch):
    cfg, out, root = trained
    checkpoint = f"{out['run_dir']}/checkpoints/last.pt"
    policy = load_policy(checkpoint)
    deploy = export(checkpoint, str(root / "onnx"))
    assert (deploy["method"], deploy["selection_module"]) == ("Ref+RMA", True)
    _noiseless_episodes(monkeypatch)
    robot, fault, env = make_robot("a1"), parse_stuck(["FL_knee=1.2"]), EnvConfig(episode_seconds=0.5)
    controller = Adaptive(policy.agent, adapt_steps=cfg.adapt_steps)
    torch_data, _ = episodes.run_episode(robot, fault, env, controller=controller)
    data, metrics = loop.run_deploy(loop.OnnxPolicy(str(root / "onnx")), robot, fault, env, noise=False,
                                    filter_config=FilterConfig(enabled=False), interpolation=False)
    steps = min(20, len(data["q_cmd"]), len(torch_data["q_cmd"]))
    apart = np.flatnonzero(np.abs(data["q_cmd"][:steps] - torch_data["q_cmd"][:steps]).max(1) >= 1e-3)
    # As for meta-SAC (tests/recipes/test_every_algorithm.py): only the step after Algorithm 2's
    # switch may differ, where the torch env's reference still follows the old leg.
    assert set(apart) <= {cfg.adapt_steps}, apart
    assert metrics["adaptation"]["predicted_leg"] == controller.predicted[0]


def test_a_run_from_the_first_runs_teacher_trains_the_same_student(trained, tmp_path):
    cfg, out, root = trained
    teacher = root / "runs" / "rma" / "teacher" / "checkpoints" / "last.pt"
    again = rma.main(parse_config(rma.Config, rma.PRESETS, [*ARGV, "--teacher", str(teacher), "--runs-dir",
                                                            str(tmp_path), "--run-name", "again"]))
    assert not (tmp_path / "again" / "teacher").exists()  # phase 1 skipped
    first = load_checkpoint(f"{out['run_dir']}/checkpoints/last.pt")["agent"]
    second = load_checkpoint(f"{again['run_dir']}/checkpoints/last.pt")["agent"]
    assert first.keys() == second.keys() and all(torch.equal(first[k], second[k]) for k in first)
    assert again["results"]["summary"] == out["results"]["summary"]
