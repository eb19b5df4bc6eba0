"""Ref-Only end to end: the healthy trot, a stuck joint, and the rollout files."""

import json

import numpy as np
import pytest

from pipeline import rollout
from pipeline.evaluation import episodes
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import parse_stuck
from pipeline.world.robots import make_robot

SECONDS, SPEED = 10.0, 0.5


def _check_healthy_trot(metrics: dict) -> None:
    assert not metrics["fell"]
    assert metrics["steps"] == metrics["nominal_steps"]
    assert metrics["distance"][0] >= 0.6 * SPEED * SECONDS
    assert metrics["max_abs_roll"] <= 0.3 and metrics["max_abs_pitch"] <= 0.3
    corr = metrics["contact_correlation"]
    assert corr["FL_HR"] > 0.5 and corr["FR_HL"] > 0.5, corr  # trot pairs in phase
    assert corr["FL_FR"] < -0.3, corr  # the two pairs in antiphase


@pytest.mark.parametrize("robot_name", ["a1", "lite3"])
def test_healthy_ref_only_trots_forward(robot_name, request):
    urdf = request.getfixturevalue("lite3_urdf") if robot_name == "lite3" else None
    robot = make_robot(robot_name, urdf)
    config = EnvConfig(episode_seconds=SECONDS, speed=SPEED)
    _, metrics = episodes.run_episode(robot, parse_stuck([]), config)
    _check_healthy_trot(metrics)


def test_rollout_cli_writes_files_and_holds_the_stuck_joint(tmp_path):
    out = tmp_path / "run"
    code = rollout.main(["--policy", "ref-only", "--stuck", "FL_knee=2.1", "HR_hip=-1.2",
                         "--seconds", "2", "--seed", "3", "--out", str(out)])
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "rollout.npz", "rollout.png"]
    data = np.load(out / "rollout.npz")
    steps = len(data["t"])
    shapes = {"base_pos": 3, "base_rpy": 3, "base_lin_vel": 3, "base_ang_vel": 3, "q": 12, "dq": 12,
              "q_cmd": 12, "q_ref": 12, "foot_contact": 4, "reward_terms": 6, "target_vel": 2}
    for key, width in shapes.items():
        assert data[key].shape == (steps, width), key
    for key in ("t", "reward", "done"):
        assert data[key].shape == (steps,), key
    # The stuck joints hold their angles (from the simulator) at every logged step.
    assert np.abs(data["q"][:, 2] - 2.1).max() < 0.01
    assert np.abs(data["q"][:, 10] - (-1.2)).max() < 0.01
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("MELV", "MERP", "return", "steps", "fell", "distance", "robot", "stuck", "speed",
                "heading", "seed"):
        assert key in metrics, key
    assert metrics["stuck"] == {"FL_knee": 2.1, "HR_hip": -1.2}
    assert metrics["seed"] == 3 and metrics["robot"] == "a1"
    # MELV is the mean of r1 over the nominal length.
    assert metrics["MELV"] == pytest.approx(data["reward_terms"][:, 0].sum() / metrics["nominal_steps"],
                                            rel=1e-5)


def test_rollout_diagonal_heading_moves_diagonally(tmp_path):
    robot = make_robot("a1")
    config = EnvConfig(episode_seconds=4.0, speed=0.4, heading=np.pi / 4)
    _, metrics = episodes.run_episode(robot, parse_stuck([]), config)
    dx, dy = metrics["distance"]
    assert not metrics["fell"]
    assert dx > 0.3 and dy > 0.3, (dx, dy)


def test_rough_terrain_runs(tmp_path):
    code = rollout.main(["--policy", "ref-only", "--terrain", "rough", "--seconds", "1",
                         "--out", str(tmp_path / "rough")])
    assert code == 0
    assert not json.loads((tmp_path / "rough" / "metrics.json").read_text())["sim_unstable"]


def test_foot_pos_is_pybullets_own_foot_link_position():
    """The env's last foot_pos equals PyBullet's link state of each foot after the episode."""
    import pybullet

    from pipeline.envs.stack import make_env
    from pipeline.world import keys
    from pipeline.world.faults import Fault

    env = make_env(make_robot("a1"), EnvConfig(episode_seconds=0.5), fault=Fault(), num_envs=1)
    data = env.rollout(12)
    sim = env.base_env.sims[0]
    expected = [pybullet.getLinkState(sim.body, link, computeForwardKinematics=1,
                                      physicsClientId=sim.p._client)[4] for link in sim.feet]
    got = data[0, -1][keys.NEXT, keys.FOOT_POS].reshape(4, 3).numpy()  # rollout: [robots, steps]
    assert np.allclose(got, np.array(expected), atol=1e-5)
    assert (got[:, 2] < 0.1).all() and np.ptp(got[:, 0]) > 0.2  # feet on the ground, front ahead of hind
    env.close()


def test_rollout_records_foot_positions_and_swing_clearance(tmp_path):
    out = tmp_path / "run"
    assert rollout.main(["--policy", "ref-only", "--seconds", "2", "--out", str(out)]) == 0
    data = np.load(out / "rollout.npz")
    assert data["foot_pos"].shape == (len(data["t"]), 4, 3)
    clearance = json.loads((out / "metrics.json").read_text())["foot_clearance"]
    assert clearance["swings"] > 8 and 0.01 < clearance["mean"] < 0.2, clearance  # a trot lifts its feet


def test_swing_clearance_of_a_hand_made_trace():
    from pipeline.world.episode import swing_clearance

    z = np.zeros((14, 4))
    contact = np.ones((14, 4))
    # FL: stance at 0.02, swing peaking at 0.10, touchdown at 0.03, a one-step blip (chatter,
    # not a swing), stance at 0.03, swing peaking at 0.06, touchdown
    z[:, 0] = [0.02, 0.05, 0.10, 0.04, 0.03, 0.035, 0.03, 0.04, 0.06, 0.05, 0.03, 0.03, 0.03, 0.03]
    contact[:, 0] = [1, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1, 1, 1, 1]
    # FR: a swing still open at the end is left out
    contact[11:, 1] = 0
    z[11:, 1] = 0.2
    out = swing_clearance(z, contact)
    assert out["FL"] == pytest.approx(((0.10 - 0.02) + (0.06 - 0.03)) / 2)
    assert out["swings"] == 2 and "FR" not in out
    assert out["mean"] == pytest.approx(out["FL"])
