"""FaultInjection on the real env: task sampling, the Table IV curriculum and the joint lock."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torchrl.envs import check_env_specs
from torchrl.envs.utils import step_mdp

from pipeline.world import keys
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import FORWARD_TASKS, FaultError, curriculum_range, parse_stuck
from pipeline.world.robots import JOINT_NAMES, make_robot
from pipeline.world.sim import SimConfig
from transforms import FaultInjection

ROBOT = make_robot("a1")
SHORT = EnvConfig(sim=SimConfig(settle_time=0.05), episode_seconds=0.2)
TASKS = ("FL_hip", ("FR_knee", "HL_ab"), "HR_knee")


@pytest.fixture
def build(env_factory):
    """make_env with the a1 and short episodes (tests/transforms/conftest.py)."""
    return env_factory


def injection(env) -> FaultInjection:
    return next(t for t in env.transform if isinstance(t, FaultInjection))


@pytest.mark.parametrize("num_envs", [1, 2])
@pytest.mark.parametrize("source", ["tasks", "fault"])
def test_specs(build, num_envs, source):
    kwargs = {"tasks": FORWARD_TASKS} if source == "tasks" else {"fault": parse_stuck(["FL_knee=2.0"])}
    env = build(num_envs=num_envs, **kwargs)
    check_env_specs(env)
    td = env.reset()
    assert td[keys.TASK_ID].shape == (num_envs, 1)
    assert td[keys.TASK_ID].dtype == torch.int64


def test_sample_draws_only_from_the_task_list():
    ft = FaultInjection(tasks=TASKS, level=4, seed=0)
    tasks = [(t,) if isinstance(t, str) else t for t in TASKS]
    seen = set()
    for _ in range(200):
        fault, index = ft.sample()
        assert fault.joints == tasks[index]
        seen.add(index)
    assert seen == {0, 1, 2}


def test_task_id_indexes_the_fault_in_the_simulator(build):
    env = build(tasks=TASKS, num_envs=2, seed=3)
    ft = injection(env)
    seen = set()
    for _ in range(6):
        td = env.reset()
        for i, sim in enumerate(env.base_env.sims):
            index = int(td[keys.TASK_ID][i])
            assert 0 <= index < len(TASKS)
            assert sim.fault.joints == ft.tasks[index]
            np.testing.assert_allclose(sim.fault.angles, ft.faults[i].angles, atol=1e-6)
            seen.add(index)
        td = env.rand_step(td)
        torch.testing.assert_close(td["next", keys.TASK_ID], td[keys.TASK_ID])
    assert len(seen) > 1


def test_level_zero_is_the_standing_angle(build):
    env = build(tasks=("FL_ab", "FR_hip", "HR_knee"), level=0, num_envs=2)
    level0 = {"ab": 0.0, "hip": -0.9, "knee": 1.8}
    for _ in range(3):
        env.reset()
        for fault in injection(env).faults:
            assert fault.angles == tuple(level0[j.split("_")[1]] for j in fault.joints)


def test_set_level_changes_the_sampling_range():
    ft = FaultInjection(tasks=("FL_knee",), level=1, seed=0)
    low = np.array([ft.sample()[0].angles[0] for _ in range(300)])
    lo, hi = curriculum_range("FL_knee", 1)
    assert np.all((low >= lo) & (low <= hi))
    ft.set_level(4)
    assert ft.level == 4
    high = np.array([ft.sample()[0].angles[0] for _ in range(300)])
    lo4, hi4 = curriculum_range("FL_knee", 4)
    assert np.all((high >= lo4) & (high <= hi4))
    assert high.max() > hi + 0.1  # level 4 reaches knee angles level 1 never draws


@pytest.mark.parametrize("level", [-1, 5])
def test_invalid_level(level):
    with pytest.raises(FaultError, match="0..4"):
        FaultInjection(tasks=("FL_knee",), level=level)
    ft = FaultInjection(tasks=("FL_knee",))
    with pytest.raises(FaultError):
        ft.set_level(level)
    assert ft.level == 0


def test_invalid_tasks():
    with pytest.raises(FaultError):
        FaultInjection()
    with pytest.raises(FaultError, match="valid choices"):
        FaultInjection(tasks=("FL_elbow",))
    with pytest.raises(FaultError, match="1..6"):
        FaultInjection(tasks=(JOINT_NAMES[:7],))


def test_fixed_fault_reports_task_minus_one(build):
    fault = parse_stuck(["HR_hip=-1.0"])
    env = build(fault=fault, num_envs=2)
    td = env.rollout(3)
    assert torch.all(td[keys.TASK_ID] == -1)
    assert torch.all(td["next", keys.TASK_ID] == -1)
    assert all(sim.fault == fault for sim in env.base_env.sims)


@pytest.mark.parametrize("specs", [
    ["FL_knee=2.0"],
    ["FL_knee=2.0", "HR_hip=-1.0"],
    ["FL_ab=0.1", "FL_hip=-0.9", "FL_knee=2.0", "HR_ab=-0.1", "HR_hip=-1.1", "HR_knee=1.9"],
], ids=["one", "two", "six"])
def test_stuck_joints_ignore_opposing_commands(build, specs):
    """Full +/- residuals, alternating every 10 steps: stuck joints hold, free joints move."""
    fault = parse_stuck(specs, ROBOT)
    env = build(EnvConfig(sim=SimConfig(settle_time=0.05), episode_seconds=2.0), fault=fault)
    stuck = torch.from_numpy(fault.mask)
    angles = torch.from_numpy(fault.angle_vector).float()[stuck]
    bound = env.action_spec.space.high
    td = env.reset()
    assert torch.all((td[keys.JOINT_POS][0, stuck] - angles).abs() < 0.01)
    positions = []
    for step in range(50):
        td[keys.ACTION] = bound if (step // 10) % 2 == 0 else -bound
        td = env.step(td)
        q = td["next", keys.JOINT_POS][0]
        err = (q[stuck] - angles).abs().max().item()
        assert err < 0.01, f"step {step}: a stuck joint drifted {err:.4f} rad"
        torch.testing.assert_close(td["next", keys.Q_CMD][0, stuck], angles)
        positions.append(q)
        td = step_mdp(td)
    positions = torch.stack(positions)
    travel = positions.max(dim=0).values - positions.min(dim=0).values
    assert torch.all(travel[~stuck] > 0.05), travel
