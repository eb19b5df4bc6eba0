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
