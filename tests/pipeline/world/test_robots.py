"""The robot registry: a robot is one builder plus one ``ROBOTS`` line, and every command takes it."""

import dataclasses
import json

import pytest

from pipeline import rollout
from pipeline.world import robots
from pipeline.world.robots import ROBOTS, RobotError, make_robot


def test_unknown_robot_names_the_choices():
    with pytest.raises(RobotError, match="valid choices: a1, lite3"):
        make_robot("b2")


def test_a_new_robot_is_one_builder_plus_one_registry_entry(monkeypatch, tmp_path):
    def soft_a1(urdf=None):  # what differs: softer gains
        return dataclasses.replace(robots.a1(urdf), name="soft_a1", kp=100.0, kd=2.0)

    monkeypatch.setitem(ROBOTS, "soft_a1", soft_a1)
    assert make_robot("soft_a1").kp == 100.0
    out = tmp_path / "roll"
    argv = ["--policy", "ref-only", "--robot", "soft_a1", "--seconds", "0.2", "--out", str(out)]
    assert rollout.main(argv) == 0
    assert json.loads((out / "metrics.json").read_text())["robot"] == "soft_a1"
