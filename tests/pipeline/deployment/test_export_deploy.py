"""ONNX export (parity with eager torch) and the torch-free deploy loop."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import torch

from pipeline.deployment import loop
from pipeline.deployment.export import PARITY_TOL, example_inputs, export, graph_modules, parity
from pipeline.deployment.loop import session
from pipeline.evaluation import episodes
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.checkpoint import save_checkpoint
from pipeline.world.command_filter import FilterConfig
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import Fault, parse_stuck
from pipeline.world.robots import JOINT_NAMES, make_robot
from pipeline.world.sim import SimConfig
from transforms import ObservationNoise

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SMALL = dict(encoder_hidden=(32,), recognizer_hidden=(32,), actor_hidden=(32, 32), critic_hidden=(32,))


def _checkpoint(path, *, latent_dim=5, residual_scale=1.0, seed=0, residual="joint", bound=0.15,
                use_context=True):
    torch.manual_seed(seed)
    agent = Agent(AgentConfig(latent_dim=latent_dim, residual_bound=bound, **SMALL))
    with torch.no_grad():  # scale > 1 gives the untrained actor residuals that matter
        agent.actor.module[0].module.net[-1].weight.mul_(residual_scale)
    config = {"robot": "a1", "experiment": "forward", "adapt_steps": 10, "residual_bound": bound,
              "speed": 0.5, "latent_dim": latent_dim, "eval_seconds": 1.0, "residual": residual,
              "use_context": use_context, **SMALL}
    save_checkpoint(str(path), {"config": config, "agent": agent.state_dict()})
    return agent


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    agent = _checkpoint(tmp / "last.pt", residual_scale=100.0)
    export(str(tmp / "last.pt"), str(tmp / "onnx"))
    return agent, tmp / "onnx"


def test_export_writes_three_graphs_with_parity(exported):
    agent, out = exported
    config = json.loads((out / "deploy.json").read_text())
    assert sorted(os.listdir(out)) == ["actor.onnx", "deploy.json", "encoder.onnx", "recognizer.onnx"]
    assert config["opset"] == 17 and config["robot"] == "a1" and len(config["joint_names"]) == 12
    assert config["action"]["bound"] == 0.15 and config["control_hz"] == 50.0
    assert config["action"]["residual"] == "joint" and config["selection_module"] is True
    assert max(config["parity_max_abs_diff"].values()) <= PARITY_TOL
    sessions = {name: session(str(out / spec["file"])) for name, spec in config["graphs"].items()}
    diff = parity(graph_modules(agent), sessions, example_inputs(agent, batch=17, context=1, seed=3))
    assert max(diff.values()) <= PARITY_TOL  # random inputs, another batch and a 1-step context


def test_parity_on_real_rollout_inputs(exported):
    agent, out = exported
    policy = loop.OnnxPolicy(str(out))
    config = EnvConfig(episode_seconds=0.6)
    data, _ = loop.run_deploy(policy, make_robot("a1"), parse_stuck(["FR_knee=2.0"]), config, seed=1)
    obs = np.concatenate([data[k] for k in ("base_lin_vel", "base_rpy", "base_ang_vel", "q", "dq",
                                            "foot_contact")], 1).astype(np.float32)
    context = np.concatenate([obs[:-1], data["q_cmd"][1:] - data["q_ref"][1:], data["reward"][1:, None],
                              obs[1:]], 1).astype(np.float32)
    z = policy.posterior(context)[0]
    with torch.no_grad():
        loc, var = agent.encoder(torch.from_numpy(context))
        action = agent.deterministic_actor()(torch.from_numpy(obs), loc.expand(len(obs), -1))
        probs = torch.softmax(agent.recognizer(loc), -1)
    got = policy.sessions["actor"].run(None, {"observation": obs, "z": np.repeat(z[None], len(obs), 0)})[0]
    assert np.abs(z - loc.numpy()).max() <= PARITY_TOL
    assert np.abs(got - action.numpy()).max() <= PARITY_TOL
    assert np.abs(policy.leg_probs(z) - probs.numpy()).max() <= PARITY_TOL


def _noiseless_episodes(monkeypatch):
    """The torch episodes without Table III's noise, so they see the deploy loop's states."""
    make_env = episodes.make_env

    def noiseless(*args, **kwargs):
        env = make_env(*args, **kwargs)
        for t in env.transform:
            if isinstance(t, ObservationNoise):
                t.std.zero_()
        return env

    monkeypatch.setattr(episodes, "make_env", noiseless)


@pytest.mark.parametrize("ramp", [False, True])
def test_deploy_loop_matches_the_torch_rollout_without_noise_or_filter(exported, monkeypatch, ramp):
    agent, out = exported
    _noiseless_episodes(monkeypatch)
    robot, fault = make_robot("a1"), parse_stuck(["HL_knee=2.1"])
    config = EnvConfig(sim=SimConfig(command_ramp=ramp), episode_seconds=1.0)  # ramp: trained with it
    controller = Adaptive(agent, adapt_steps=10)
    torch_data, torch_metrics = episodes.run_episode(robot, fault, config, controller=controller)
    data, metrics = loop.run_deploy(loop.OnnxPolicy(str(out)), robot, fault, config,
                                      filter_config=FilterConfig(enabled=False), interpolation=ramp,
                                      noise=False)
    residual = np.abs(data["q_cmd"] - data["q_ref"]).max()
    assert residual > 0.05  # the actor really acts, so the comparison means something
    assert np.abs(data["q_cmd"][:20] - torch_data["q_cmd"][:20]).max() < 1e-3
    assert metrics["adaptation"]["predicted_leg"] == torch_metrics["adaptation"]["predicted_leg"]
    assert metrics["MELV"] == pytest.approx(torch_metrics["MELV"], abs=0.02)
    assert metrics["MERP"] == pytest.approx(torch_metrics["MERP"], abs=0.02)


@pytest.mark.parametrize(("residual", "bound", "use_context"), [
    ("standing", 0.8, True),  # NoRef+MetaRL: over the standing pose, no RAG
    ("foothold", 0.04, True),  # Foothold+MetaRL: foot-target offsets (m), then IK
    ("joint", 0.15, False),  # Ref+PartSAC, REDQ: no selection module
], ids=["noref", "foothold", "no-selection-module"])
def test_every_action_meaning_deploys_as_its_torch_rollout(tmp_path, monkeypatch, residual, bound,
                                                           use_context):
    """The deploy loop reads the action as the run trained it, and never runs Algorithm 2 for a
    policy that has no selection module (its evaluation keeps z = 0 and the reference leg FL)."""
    agent = _checkpoint(tmp_path / "last.pt", residual_scale=100.0, residual=residual, bound=bound,
                        use_context=use_context)
    config = export(str(tmp_path / "last.pt"), str(tmp_path / "onnx"))
    assert (config["action"]["residual"], config["selection_module"]) == (residual, use_context)
    _noiseless_episodes(monkeypatch)
    robot, fault = make_robot("a1"), parse_stuck(["HL_knee=2.1"])
    env = EnvConfig(episode_seconds=0.6)
    controller = Adaptive(agent, adapt_steps=10, use_context=use_context)
    torch_data, torch_metrics = episodes.run_episode(robot, fault, env, controller=controller,
                                                     residual=residual, residual_bound=bound)
    data, metrics = loop.run_deploy(loop.OnnxPolicy(str(tmp_path / "onnx")), robot, fault, env, noise=False,
                                    filter_config=FilterConfig(enabled=False), interpolation=False)
    steps = min(20, len(data["q_cmd"]), len(torch_data["q_cmd"]))
    assert np.abs(data["q_cmd"][:steps] - data["q_ref"][:steps]).max() > 0.02  # the actor acts
    assert np.abs(data["q_cmd"][:steps] - torch_data["q_cmd"][:steps]).max() < 1e-3
    assert np.abs(data["q_ref"][:steps] - torch_data["q_ref"][:steps]).max() < 1e-3
    ours, theirs = metrics.get("adaptation", {}), torch_metrics.get("adaptation", {})
    assert ("predicted_leg" in ours) == ("predicted_leg" in theirs) == use_context  # Algorithm 2 or not
    if use_context:
        assert ours["predicted_leg"] == theirs["predicted_leg"]
    else:
        assert metrics["reference_leg"] == theirs["reference_leg"] == "FL"


def test_an_export_from_before_the_action_was_recorded_is_refused_in_one_line(exported, tmp_path):
    _, out = exported
    old = tmp_path / "old"
    shutil.copytree(out, old)
    config = json.loads((old / "deploy.json").read_text())
    config["action"] = {"kind": "residual added to the RAG's joint command", "bound_rad": 0.15}
    del config["selection_module"]
    (old / "deploy.json").write_text(json.dumps(config))
    with pytest.raises(loop.BadInput, match="re-exported with pipeline.export") as err:
        loop.OnnxPolicy(str(old))
    assert "\n" not in str(err.value)


def test_the_deploy_loops_online_module_matches_the_torch_one(exported, monkeypatch):
    """The same rolling contexts, readings and decisions from the ONNX graphs as from the torch
    modules, around a mid-episode onset (noise and filter off, so both see the same states)."""
    from pipeline.learn.online_adaptation import OnlineAdaptive
    from pipeline.world.online_selection import OnlineSelectionConfig

    agent, out = exported
    _noiseless_episodes(monkeypatch)
    robot, fault = make_robot("a1"), parse_stuck(["FL_knee=2.1"])
    config = EnvConfig(episode_seconds=1.2, onset_seconds=0.4)
    # an untrained recognizer reads every leg near 0.25-0.29: a low bar makes it decide
    online = OnlineSelectionConfig(window=10, every=4, confidence=0.26, hold=2)
    controller = OnlineAdaptive(agent, config=online)
    torch_data, torch_metrics = episodes.run_episode(robot, fault, config, controller=controller)
    data, metrics = loop.run_deploy(loop.OnnxPolicy(str(out)), robot, fault, config,
                                    filter_config=FilterConfig(enabled=False), interpolation=False,
                                    noise=False, online=online)
    ours, theirs = metrics["adaptation"], torch_metrics["adaptation"]
    assert metrics["onset_step"] == torch_metrics["onset_step"] == 20
    assert len(ours["readings"]) == len(theirs["readings"]) >= 5
    for a, b in zip(ours["readings"], theirs["readings"]):
        assert (a["step"], a["leg"], a["decided"]) == (b["step"], b["leg"], b["decided"])
        assert a["probability"] == pytest.approx(b["probability"], abs=1e-4)
    assert ours["decisions"] == theirs["decisions"] and ours["decisions"]  # a decision was made
    assert np.abs(data["q_cmd"][:30] - torch_data["q_cmd"][:30]).max() < 1e-3


def test_deploy_cli_healthy_episode_runs_without_torch(tmp_path):
    _checkpoint(tmp_path / "last.pt")  # the usual near-zero initial residual: about the RAG
    export(str(tmp_path / "last.pt"), str(tmp_path / "onnx"))
    code = (  # any import of torch raises, and torch must not be loaded at the end
        "import sys\n"
        "class NoTorch:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] == 'torch':\n"
        "            raise ImportError('torch is blocked on the deploy path')\n"
        "sys.meta_path.insert(0, NoTorch())\n"
        "from pipeline.deploy import main\n"
        f"rc = main(['--onnx', {str(tmp_path / 'onnx')!r}, '--seconds', '2', '--sim-hz', '500', "
        f"'--out', {str(tmp_path / 'out')!r}])\n"
        "assert 'torch' not in sys.modules\n"
        "sys.exit(rc)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["steps"] == 100 and not metrics["fell"] and metrics["sim_hz"] == 500
    assert metrics["adaptation"]["adapt_steps"] == 10 and metrics["MELV"] > 0.5
    assert np.load(tmp_path / "out" / "rollout.npz")["q_cmd"].shape == (100, 12)


def test_deploy_at_another_motor_rate(exported):
    _, out = exported
    policy = loop.OnnxPolicy(str(out))
    config = EnvConfig(sim=SimConfig(sim_hz=2000.0, action_repeat=40), episode_seconds=0.4)
    data, metrics = loop.run_deploy(policy, make_robot("a1"), Fault(), config)
    assert metrics["steps"] == 20 and np.all(np.isfinite(data["q"]))


def _bad(tmp_path, argv, capsys):
    from pipeline import deploy

    try:
        code = deploy.main([*argv, "--out", str(tmp_path / "o")])
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1, lines
    assert not (tmp_path / "o").exists()
    return lines[0]


def test_a_folder_without_an_export_by_subprocess_is_one_line_and_exit_2(tmp_path):
    """The one subprocess of this entry point: the real exit code and stderr, no traceback."""
    proc = subprocess.run([sys.executable, "-m", "pipeline.deploy", "--onnx", str(tmp_path), "--out",
                           str(tmp_path / "o")], cwd=ROOT, capture_output=True, text=True, timeout=300)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "no deploy.json" in lines[0], proc.stderr
    assert not (tmp_path / "o").exists()


def test_malformed_or_mismatched_onnx_directories_fail_cleanly(exported, tmp_path, capsys):
    _, out = exported
    assert "no deploy.json" in _bad(tmp_path, ["--onnx", str(tmp_path)], capsys)
    broken = tmp_path / "broken"
    shutil.copytree(out, broken)
    (broken / "actor.onnx").write_bytes(b"not a graph")
    assert "actor.onnx is not a loadable ONNX graph" in _bad(tmp_path, ["--onnx", str(broken)], capsys)
    other = tmp_path / "other"
    _checkpoint(tmp_path / "z3.pt", latent_dim=3)
    export(str(tmp_path / "z3.pt"), str(other))
    mixed = tmp_path / "mixed"
    shutil.copytree(out, mixed)
    shutil.copy(other / "actor.onnx", mixed / "actor.onnx")
    assert "different exports" in _bad(tmp_path, ["--onnx", str(mixed)], capsys)
    assert "Nyquist" in _bad(tmp_path, ["--onnx", str(out), "--cutoff-hz", "30"], capsys)
    assert "multiple of the 50 Hz" in _bad(tmp_path, ["--onnx", str(out), "--sim-hz", "1010"], capsys)


def test_bad_onset_or_selection_flags_of_the_deploy_loop(exported, tmp_path, capsys):
    _, out = exported
    onnx = ["--onnx", str(out)]
    assert "onset 25.0 s is out of range" in _bad(tmp_path, [*onnx, "--stuck", "FL_knee=2", "--onset", "25"],
                                                  capsys)
    assert "valid: one" in _bad(tmp_path, [*onnx, "--no-adapt", "--selection", "online"], capsys)
    hold = _bad(tmp_path, [*onnx, "--selection", "online", "--hold", "0"], capsys)
    assert "online selection hold 0" in hold


def test_online_selection_for_a_policy_without_a_selection_module_is_one_line(tmp_path, capsys):
    _checkpoint(tmp_path / "last.pt", use_context=False)
    export(str(tmp_path / "last.pt"), str(tmp_path / "onnx"))
    err = _bad(tmp_path, ["--onnx", str(tmp_path / "onnx"), "--selection", "online"], capsys)
    assert "has no selection module" in err and "valid: --selection once" in err
    with pytest.raises(loop.BadInput, match="has no selection module"):  # the library refuses it too
        loop.check_selection(loop.OnnxPolicy(str(tmp_path / "onnx")), object())


def test_deploy_cli_online_with_onset_writes_the_modules_record(exported, tmp_path):
    from pipeline import deploy

    _, out = exported
    assert deploy.main(["--onnx", str(out), "--stuck", "FR_knee=2.0", "--onset", "0.5", "--seconds", "1.5",
                        "--selection", "online", "--window", "10", "--every", "5",
                        "--out", str(tmp_path / "o")]) == 0
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert metrics["onset_step"] == 25 and metrics["adaptation"]["selection"] == "online"
    assert len(metrics["adaptation"]["readings"]) == (75 - 10) // 5 + 1  # full after 10, then every 5


def test_the_same_onnx_policy_runs_in_both_engines_through_one_deploy_loop(exported):
    import mujoco  # noqa: F401  (the sim2sim extra)
    _, out = exported
    policy = loop.OnnxPolicy(str(out))
    runs = {}
    for engine in ("pybullet", "mujoco"):
        config = EnvConfig(sim=SimConfig(engine=engine), episode_seconds=0.6)
        runs[engine] = loop.run_deploy(policy, make_robot("a1"), parse_stuck(["FR_knee=2.0"]), config, seed=1)
    (a, ma), (b, mb) = runs["pybullet"], runs["mujoco"]
    assert set(a) == set(b) and all(np.shape(a[k]) == np.shape(b[k]) for k in a)
    assert ma["adaptation"]["adapt_steps"] == mb["adaptation"]["adapt_steps"] == 10
    assert not np.allclose(a["q"], b["q"])  # two engines, not one run twice
    knee = JOINT_NAMES.index("FR_knee")  # held in both, within the stuck-joint tolerance
    assert np.abs(a["q"][:, knee] - 2.0).max() < 0.02 and np.abs(b["q"][:, knee] - 2.0).max() < 0.02


@pytest.mark.slow
def test_sim2sim_writes_its_table_and_figure(exported, tmp_path):
    import mujoco  # noqa: F401  (the sim2sim extra)

    from pipeline import sim2sim

    _, out = exported
    assert sim2sim.main(["--onnx", str(out), "--out", str(tmp_path / "s"), "--seeds", "0",
                         "--seconds", "0.4"]) == 0
    record = json.loads((tmp_path / "s" / "sim2sim.json").read_text())
    rows = record["table"]
    assert len(rows) == 16 * 2 + 1  # 16 cells x (Ref-Only, policy) + healthy Ref-Only
    assert all("pybullet" in r and "mujoco" in r for r in rows)
    assert (tmp_path / "s" / "sim2sim.png").stat().st_size > 10_000
    assert "MELV ratio" in (tmp_path / "s" / "sim2sim.md").read_text()
