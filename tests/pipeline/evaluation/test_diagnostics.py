"""The selection module's diagnostics: probe and recognizer on synthetic z, the ablations' swap,
fresh contexts that never come from a buffer, and ``python -m pipeline.evaluate --diagnose``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from pipeline.evaluation import diagnostics
from pipeline.evaluation.diagnostics import (
    AblatedAdaptive,
    kl_per_dim,
    other_task_donors,
    probe_accuracy,
    recognizer_report,
    switch_recovery,
)
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.runspec import agent_from_checkpoint
from pipeline.world.faults import reference_leg_avoiding

TASKS = np.repeat(["FL_hip", "FL_knee", "FR_hip", "HR_knee"], 30)


def test_a_probe_reads_a_z_that_encodes_the_task_and_not_noise():
    rng = np.random.default_rng(0)
    centres = {t: rng.normal(size=5) * 3 for t in set(TASKS)}
    encoded = np.stack([centres[t] for t in TASKS]) + 0.3 * rng.normal(size=(len(TASKS), 5))
    good, noise = probe_accuracy(encoded, TASKS), probe_accuracy(rng.normal(size=(len(TASKS), 5)), TASKS)
    assert good["logistic"] > 0.95 and good["knn"] > 0.95
    assert good["chance"] == pytest.approx(0.25)
    assert noise["logistic"] < 0.45 and noise["knn"] < 0.45  # chance is 0.25


def test_recognizer_report_counts_each_leg_apart():
    true = np.array(["FL"] * 4 + ["FR"] * 4)
    predicted = np.array(["FL", "FL", "FL", "HL", "FR", "FR", "FR", "FR"])
    report = recognizer_report(true, predicted)
    assert report == {"accuracy": 7 / 8, "per_leg": {"FL": 0.75, "FR": 1.0}, "contexts": 8}


def test_switch_recovery_is_the_recognizers_share_of_the_oracles_gain():
    def rows(recognizer, oracle, never):
        return {f"z=inferred,leg={k}": {"MELV": v} for k, v in
                (("recognizer", recognizer), ("oracle", oracle), ("never", never))}

    got = switch_recovery(rows(0.55, 0.60, 0.40))
    assert got["oracle_gain"] == pytest.approx(0.20) and got["recovered"] == pytest.approx(0.75)
    assert switch_recovery(rows(0.60, 0.60, 0.40))["recovered"] == pytest.approx(1.0)
    assert switch_recovery(rows(0.50, 0.45, 0.50))["recovered"] is None  # the oracle gains nothing


def test_kl_per_dim_is_zero_at_the_prior_and_grows_with_the_mean():
    z, var = np.zeros((3, 2)), np.ones((3, 2))
    z[:, 1] = 2.0
    assert kl_per_dim(z, var) == pytest.approx([0.0, 2.0])  # 0.5 * mu^2


def test_other_task_donors_always_give_another_injured_leg():
    legs = ["FL", "FL", "FR", "FR", "HL"]
    donors = other_task_donors(legs)
    assert all(legs[d] != legs[i] for i, d in enumerate(donors))
    assert other_task_donors(["FL", "FL"]) == [0, 1]  # nobody to swap with: z kept


def test_other_task_donors_on_one_leg_give_another_joint_of_it():
    # The diagonal experiment's FL-joint tasks at Fig. 3's two cases: every robot has FL injured.
    tasks = ["FL_ab", "FL_ab", "FL_hip", "FL_hip", "FL_knee", "FL_knee"]
    donors = other_task_donors(["FL"] * 6, tasks)
    assert all(tasks[d] != tasks[i] for i, d in enumerate(donors))
    assert other_task_donors(["FL", "FR"], ["FL_ab", "FR_ab"]) == [1, 0]  # another leg comes first
    assert other_task_donors(["FL", "FL"], ["FL_ab", "FL_ab"]) == [0, 1]


def test_z_ablations_give_every_robot_its_task_for_the_donors(monkeypatch):
    seen = []

    def fake_episodes(robot, faults, env_config, *, controller, **kwargs):
        seen.append((controller.z_mode, controller.true_legs, controller.tasks))
        return [({}, {"MELV": 0.5, "MERP": 0.9}) for _ in faults]

    class Spec:
        adapt_steps = 1

        def method_kwargs(self):
            return {"residual": "joint", "residual_bound": 0.15, "use_context": True}

        def eval_env_config(self):
            return None

    monkeypatch.setattr(diagnostics, "run_episodes", fake_episodes)
    small = dict(encoder_hidden=(8,), recognizer_hidden=(8,), actor_hidden=(8,), critic_hidden=(8,))
    agent = Agent(AgentConfig(**small))
    rows = diagnostics.z_ablations(agent, Spec(), None, ["FL_ab", "FL_knee"], cases=("one", "two"))
    assert rows["z=other_task,leg=recognizer"] == {"MELV": 0.5, "MERP": 0.9, "episodes": 4}
    other = [entry for entry in seen if entry[0] == "other_task"]
    assert other == [("other_task", ["FL"] * 4, ["FL_ab", "FL_ab", "FL_knee", "FL_knee"])]


class _FakeRAG:
    def __init__(self, n):
        self.reference_legs = ["FL"] * n

    def set_reference_leg(self, leg, index):
        self.reference_legs[index] = leg


def _adapted(controller, agent, loc, legs):
    controller.rag, controller.true_legs = _FakeRAG(len(legs)), legs
    controller._adapted(loc)
    return controller


def test_the_other_task_ablation_swaps_z_between_robots_and_nothing_else():
    torch.manual_seed(0)
    small = dict(encoder_hidden=(8,), recognizer_hidden=(8,), actor_hidden=(8,), critic_hidden=(8,))
    agent = Agent(AgentConfig(**small))
    legs = ["FL", "FL", "FR", "FR"]
    loc = torch.randn(4, 5)
    plain = _adapted(Adaptive(agent, adapt_steps=1), agent, loc, legs)
    swapped = _adapted(AblatedAdaptive(agent, z_mode="other_task", adapt_steps=1), agent, loc, legs)
    assert torch.equal(swapped.z, loc[other_task_donors(legs)]) and not torch.equal(swapped.z, plain.z)
    # The recognizer read the robot's own z, and the RAG switched as Algorithm 2 would.
    assert swapped.predicted == plain.predicted
    assert swapped.rag.reference_legs == plain.rag.reference_legs
    zero = _adapted(AblatedAdaptive(agent, z_mode="zero", adapt_steps=1), agent, loc, legs)
    assert torch.equal(zero.z, torch.zeros_like(loc)) and zero.rag.reference_legs == plain.rag.reference_legs
    never = _adapted(AblatedAdaptive(agent, leg_mode="never", adapt_steps=1), agent, loc, legs)
    assert never.rag.reference_legs == ["FL"] * 4 and torch.equal(never.z, loc)
    one_leg = ["FL_ab", "FL_ab", "FL_hip", "FL_knee"]
    same_leg = _adapted(AblatedAdaptive(agent, z_mode="other_task", tasks=one_leg, adapt_steps=1),
                        agent, loc, ["FL"] * 4)
    assert torch.equal(same_leg.z, loc[other_task_donors(["FL"] * 4, one_leg)])
    assert not torch.equal(same_leg.z, loc)  # with one leg, z still comes from another joint's robot
    oracle = _adapted(AblatedAdaptive(agent, leg_mode="oracle", adapt_steps=1), agent, loc, legs)
    assert oracle.rag.reference_legs == [reference_leg_avoiding([leg]) for leg in legs]


def test_the_oracles_z_is_ablated_at_the_start_as_algorithm_2s_is_after_adaptation():
    from pipeline.envs.stack import find_rag, make_env
    from pipeline.world.faults import parse_stuck
    from pipeline.world.robots import make_robot

    torch.manual_seed(0)
    small = dict(encoder_hidden=(8,), recognizer_hidden=(8,), actor_hidden=(8,), critic_hidden=(8,))
    agent = Agent(AgentConfig(**small, latent_source="oracle"))
    faults = [parse_stuck(["FL_knee=1.2"]), parse_stuck(["FR_hip=-0.6"])]
    legs = ["FL", "FR"]

    def reset(**modes):
        controller = AblatedAdaptive(agent, adapt_steps=5, true_legs=legs, use_context=False, **modes)
        env = make_env(make_robot("a1"), fault=faults, num_envs=2)
        controller.reset(env)
        return controller.z, find_rag(env).reference_legs

    z, refs = reset()
    assert refs == ["FR", "FL"] and not torch.equal(z[0], z[1])  # the oracle's own z and leg
    zero, _ = reset(z_mode="zero")
    other, _ = reset(z_mode="other_task")
    assert torch.equal(zero, torch.zeros_like(z)) and torch.equal(other, z.flip(0))
    assert reset(leg_mode="never")[1] == ["FL", "FL"] and reset(leg_mode="oracle")[1] == ["FR", "FL"]


def test_held_out_contexts_come_from_fresh_simulators_never_from_a_buffer(micro_runs, monkeypatch):
    from pipeline.learn import buffers

    checkpoint = str(Path(micro_runs.get()["run_dir"]) / "checkpoints/last.pt")  # trained before the patch

    def forbidden(*args, **kwargs):
        raise AssertionError("a diagnostic read a replay or context buffer")

    monkeypatch.setattr(buffers.TaskBuffers, "sample", forbidden)
    monkeypatch.setattr(buffers.TaskBuffers, "sample_context", forbidden)
    from pipeline.evaluation import policy_rollout

    seeds, real = [], policy_rollout.run_episodes

    def recording(robot, faults, config, *, seed, **kwargs):
        seeds.append(seed)
        return real(robot, faults, config, seed=seed, **kwargs)

    monkeypatch.setattr(policy_rollout, "run_episodes", recording)
    agent, robot, spec = agent_from_checkpoint(checkpoint)
    out = diagnostics.held_out_contexts(agent, spec, robot, ["FL_hip", "FR_knee"], per_task=3)
    assert list(out["task"]) == ["FL_hip"] * 3 + ["FR_knee"] * 3 and out["z"].shape == (6, 5)
    assert seeds == [diagnostics.DIAGNOSTIC_SEED, diagnostics.DIAGNOSTIC_SEED + 1]  # no training seed
    assert (out["var"] < 1.0).all()  # a posterior over 10 context steps, not the prior


def test_diagnose_on_a_smoke_checkpoint_writes_every_diagnostic(micro_runs, tmp_path, capsys):
    from pipeline import evaluate

    ckpt = str(Path(micro_runs.get()["run_dir"]) / "checkpoints/last.pt")
    capsys.readouterr()
    assert evaluate.main(["--checkpoint", ckpt, "--diagnose", "--per-task", "2", "--seeds", "0",
                          "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "diagnostics.json").read_text())
    assert result["recognizer"]["contexts"] == 8 and set(result["recognizer"]["per_leg"]) == {"FL", "FR"}
    assert len(result["kl_per_dim"]) == 5
    modes = set(result["ablations"]["train"])
    assert modes == {"z=inferred,leg=recognizer", "z=zero,leg=recognizer", "z=other_task,leg=recognizer",
                     "z=inferred,leg=oracle", "z=inferred,leg=never"}
    assert all(row["episodes"] == 8 for row in result["ablations"]["train"].values())  # 4 tasks x 2 cases
    assert set(result["ablations"]["validation"]) == modes  # and at the validation split's own angles
    assert all(row["episodes"] == 8 for row in result["ablations"]["validation"].values())
    assert set(result["switch"]) == {"train", "validation"}
    out = capsys.readouterr().out
    assert "recognizer" in out and "reference-leg switch, train" in out


def test_diagnose_refuses_a_checkpoint_without_selection_module(micro_runs, tmp_path, capsys):
    from pipeline import evaluate

    ckpt = str(Path(micro_runs.get("part_sac")["run_dir"]) / "checkpoints/last.pt")
    capsys.readouterr()  # the run's own progress bars
    assert evaluate.main(["--checkpoint", ckpt, "--diagnose", "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no selection module" in err
    assert not (tmp_path / "d").exists()


def test_diagnose_on_a_bad_checkpoint_is_one_line_and_exit_2(tmp_path, capsys):
    from pipeline import evaluate

    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    assert evaluate.main(["--checkpoint", str(bad), "--diagnose", "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error:") and not (tmp_path / "d").exists()


def test_diagnose_leaves_the_callers_random_stream_as_it_was(micro_runs):
    agent, robot, spec = agent_from_checkpoint(str(Path(micro_runs.get()["run_dir"]) / "checkpoints/last.pt"))
    torch.manual_seed(7)
    expected = torch.rand(3)
    torch.manual_seed(7)
    diagnostics.diagnose(agent, spec, robot, per_task=2, ablations=False)  # its episodes seed torch
    assert torch.equal(torch.rand(3), expected)


def _falls_on(task_indices: set, monkeypatch):
    """Make every robot of the tasks at ``task_indices`` fall before its context is full: that
    task's controller ends with no prediction, as Algorithm 2's does when every robot fell.
    ``held_out_contexts`` seeds task t's episode with DIAGNOSTIC_SEED + t."""
    real = diagnostics.checkpoint_episodes

    def falling(*args, seed, **kwargs):
        out, controller = real(*args, seed=seed, **kwargs)
        if seed - diagnostics.DIAGNOSTIC_SEED in task_indices:
            controller.predicted = None
        return out, controller

    monkeypatch.setattr(diagnostics, "checkpoint_episodes", falling)


def test_diagnose_leaves_out_a_task_whose_robots_all_fell_and_names_it(tmp_path, monkeypatch):
    from pipeline.world.errors import RunFailure
    from tests.conftest import untrained_run

    agent, robot, spec = agent_from_checkpoint(str(untrained_run(tmp_path / "r") / "checkpoints/last.pt"))
    tasks = list(spec.splits()["train"])
    _falls_on({1}, monkeypatch)
    with pytest.raises(RunFailure, match=f"every robot with {tasks[1]} fell"):
        diagnostics.held_out_contexts(agent, spec, robot, tasks, per_task=2)  # the default still refuses
    out = diagnostics.diagnose(agent, spec, robot, per_task=2, ablations=False)
    assert out["fell_before_context"] == [tasks[1]]
    assert out["recognizer"]["contexts"] == 2 * (len(tasks) - 1)
    metrics = diagnostics.diagnostic_metrics(out)
    assert metrics["diag/tasks_fell_before_context"] == 1.0 and "diag/recognizer_accuracy" in metrics
    assert f"left out, every robot fell before its context was full: {tasks[1]}" in \
        diagnostics.format_diagnostics(out)


def test_diagnose_of_a_policy_that_always_falls_reports_it_without_numbers(tmp_path, monkeypatch):
    from tests.conftest import untrained_run

    agent, robot, spec = agent_from_checkpoint(str(untrained_run(tmp_path / "r") / "checkpoints/last.pt"))
    tasks = list(spec.splits()["train"])
    _falls_on(set(range(len(tasks))), monkeypatch)
    out = diagnostics.diagnose(agent, spec, robot, per_task=2, ablations=False)
    assert out["fell_before_context"] == tasks and "recognizer" not in out and "kl_per_dim" not in out
    assert diagnostics.diagnostic_metrics(out) == {"diag/tasks_fell_before_context": float(len(tasks))}
    assert "so there is no z to diagnose" in diagnostics.format_diagnostics(out)


def test_the_closing_diagnostics_beside_the_evaluation_equal_this_process_s(micro_runs):
    # the recipe's last minutes: diagnose in a spawned process at one thread while it evaluates
    agent, robot, spec = agent_from_checkpoint(str(Path(micro_runs.get()["run_dir"]) / "checkpoints/last.pt"))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        here = diagnostics.diagnose(agent, spec, robot, per_task=2, ablations=True)
    finally:
        torch.set_num_threads(threads)
    beside = diagnostics.DiagnoseBeside(agent, spec, robot, per_task=2, ablations=True)
    with torch.no_grad():  # weights changed after the start: the job reads the copy it was given
        for p in agent.parameters():
            p.add_(1.0)
    there = beside.result()
    assert json.dumps(there, sort_keys=True, default=str) == json.dumps(here, sort_keys=True, default=str)
    assert set(here["ablations"]) >= {"train"} and here["recognizer"]
    changed = diagnostics.diagnose(agent, spec, robot, per_task=2, ablations=True)
    assert json.dumps(changed, sort_keys=True, default=str) != json.dumps(here, sort_keys=True, default=str)
