"""The TorchRL env and the gymnasium env over the same simulator."""

import json

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from torchrl.envs import check_env_specs

import pipeline  # noqa: F401  (registers the gymnasium id)
from pipeline import ENV_ID, bench
from pipeline.envs.quadruped import QuadrupedEnv
from pipeline.envs.stack import find_transform, make_env
from pipeline.world import keys
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import Fault, parse_stuck
from pipeline.world.robots import JOINT_NAMES, make_robot
from pipeline.world.sim import SimConfig
from transforms import FaultInjection

SHORT = EnvConfig(sim=SimConfig(settle_time=0.05), episode_seconds=0.2)


def zero_policy(td):
    return td.set(keys.ACTION, torch.zeros(*td.batch_size, 12))


def test_base_env_specs_and_named_state():
    env = QuadrupedEnv(make_robot("a1"), SHORT)
    check_env_specs(env)
    td = env.reset()
    parts = [td[k] for k, _ in keys.STATE_LAYOUT]
    assert td[keys.OBSERVATION].shape[-1] == keys.STATE_DIM == 37
    assert torch.equal(torch.cat(parts, -1), td[keys.OBSERVATION])


def test_episode_truncates_at_configured_length():
    env = make_env(make_robot("a1"), SHORT)
    td = env.rollout(100, zero_policy)
    assert td.shape[-1] == SHORT.max_steps == 10
    assert td["next", "truncated"][0, -1].item() and not td["next", "terminated"][0, -1].item()


def test_blown_up_simulation_ends_the_episode_with_a_flag():
    env = make_env(make_robot("a1"), SHORT)
    td = env.reset()
    sim = env.base_env.sims[0]
    sim.p.resetBaseVelocity(sim.body, [float("nan"), 0, 0], [0, 0, 0])
    td = env.step(zero_policy(td))
    nxt = td["next"]
    assert nxt[keys.UNSTABLE].all() and nxt["terminated"].all() and nxt["done"].all()
    assert torch.isfinite(nxt[keys.OBSERVATION]).all() and torch.isfinite(nxt[keys.REWARD]).all()
    # The next episode starts from a fresh world, standing.
    td = env.reset()
    assert not td[keys.UNSTABLE].any() and 0.15 < td[keys.BASE_POS][0, 2].item() < 0.4
    td = env.rollout(5, zero_policy)
    assert not td["next", keys.UNSTABLE].any()


def test_batched_env_resets_only_the_done_robot():
    env = make_env(make_robot("a1"), SHORT, tasks=["FL_knee", "HR_hip"], level=3, num_envs=2, seed=1)
    td = env.reset()
    faults_before = list(find_transform(env, FaultInjection).faults)
    td = env.rollout(3, zero_policy, auto_reset=False, tensordict=td)[..., -1]["next"]
    reset = torch.tensor([[True], [False]])
    out = env.reset(td.set("_reset", reset))
    faults_after = find_transform(env, FaultInjection).faults
    assert faults_after[1] == faults_before[1]
    assert env.base_env._steps.tolist() == [0, 3]
    assert out[keys.BASE_POS].shape == (2, 3)


def test_gymnasium_env_checks_and_holds_a_stuck_joint():
    env = gym.make(ENV_ID, stuck={"FL_knee": 2.0}, episode_seconds=0.5)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert info["stuck"] == {"FL_knee": 2.0}
    assert set(obs) == {k for k, _ in keys.STATE_LAYOUT} | {keys.Q_REF}
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(env.action_space.high)
        assert abs(obs[keys.JOINT_POS][2] - 2.0) < 0.01
        assert info[keys.REWARD_TERMS].shape == (6,)
    env.close()


def test_fixed_healthy_fault_matches_bare_sim_reset():
    from pipeline.world.pybullet_sim import QuadrupedSim

    env = make_env(make_robot("a1"), SHORT, fault=Fault(), seed=0)
    td = env.reset()
    assert td["task_id"].item() == -1
    bare = QuadrupedSim(make_robot("a1"), SHORT.sim, seed=0).reset(Fault(), target_vel=SHORT.target_vel)
    for key in (keys.JOINT_POS, keys.JOINT_VEL, keys.BASE_RPY, keys.Q_CMD):
        assert torch.allclose(td[key][0], torch.as_tensor(bare[key], dtype=torch.float32), atol=1e-6), key
    env.close()


def test_env_benchmark_runs_and_writes_json(tmp_path):
    out = tmp_path / "bench.json"
    assert bench.main(["env", "--steps", "5", "--rounds", "1", "--num-envs", "1", "2",
                       "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert [row["num_envs"] for row in result["rows"]] == [1, 2]
    assert result["steps_per_round"] == 5 and result["rounds"] == 1
    for row in result["rows"]:  # each side reports its best round of the ones it timed
        assert len(row["bare_all"]) == len(row["torchrl_all"]) == 1
        assert row["bare_steps_per_s"] == max(row["bare_all"])
        assert row["torchrl_steps_per_s"] == max(row["torchrl_all"])


def test_env_benchmark_on_mujoco_times_it_against_pybullet(tmp_path):
    import mujoco  # noqa: F401  (the sim2sim extra)
    out = tmp_path / "bench.json"
    assert bench.main(["env", "--steps", "5", "--rounds", "2", "--num-envs", "1", "--engine", "mujoco",
                       "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    vs = result["vs_pybullet"]
    assert result["engine"] == "mujoco" and set(vs["steps_per_s"]) == {"mujoco", "pybullet"}
    assert len(vs["all"]["mujoco"]) == len(vs["all"]["pybullet"]) == 2  # interleaved rounds
    speed = vs["steps_per_s"]
    assert vs["step_cost_vs_pybullet"] == pytest.approx(speed["pybullet"] / speed["mujoco"])


def _short_faulty_env():
    return make_env(make_robot("a1"), SHORT, tasks=["FL_knee"])


@pytest.mark.slow  # 11 s: two spawned worker processes
def test_env_runs_inside_parallel_env():
    from torchrl.envs import ParallelEnv

    env = ParallelEnv(2, _short_faulty_env)
    try:
        check_env_specs(env)
        td = env.rollout(4, zero_policy, break_when_any_done=False)
        assert td.batch_size[:2] == (2, 1)
        assert (td["next", keys.JOINT_POS][..., 2] - 1.8).abs().max() < 0.01  # level 0: standing knee
    finally:
        env.close()


def test_command_ramp_steps_through_the_interpolated_substeps():
    from pipeline.world.faults import parse_stuck
    from pipeline.world.pybullet_sim import QuadrupedSim
    from pipeline.world.world import interpolate

    robot = make_robot("a1")
    fault = parse_stuck(["FR_knee=2.0"], robot)
    ramped, held = (QuadrupedSim(robot, SimConfig(command_ramp=ramp)) for ramp in (True, False))
    starts = [sim.reset(fault)[keys.Q_CMD] for sim in (ramped, held)]
    targets = [robot.standing_pose + 0.1 * np.sin(np.arange(12) + k) for k in range(3)]
    previous = np.clip(starts[1], robot.joint_lower, robot.joint_upper)
    for target in targets:  # the held sim is given the ramp's rows explicitly
        a = ramped.step(target)
        b = held.step(interpolate(previous, np.clip(target, robot.joint_lower, robot.joint_upper), 20))
        previous = np.clip(target, robot.joint_lower, robot.joint_upper)
        for key in (keys.JOINT_POS, keys.Q_CMD):
            assert np.array_equal(a[key], b[key]), key
    ramped.reset(fault)
    held.reset(fault)
    q_ramped, q_held = (sim.step(targets[0])[keys.JOINT_POS] for sim in (ramped, held))
    assert not np.array_equal(q_ramped, q_held)  # a ramp is not a hold
    for sim in (ramped, held):
        sim.close()


def test_fault_kinds_reach_the_sim_through_fault_injection_and_the_gym_env():
    from pipeline.world.faults import parse_faults

    robot = make_robot("a1")
    fault = parse_faults(["FL_knee=free", "HR_hip=weak:0.3", "FR_hip=-1.0"])
    env = make_env(robot, SHORT, fault=fault, num_envs=2)
    env.rollout(3)
    sim = env.base_env.sims[1]
    assert set(env.base_env.faults[1].specs()) == set(fault.specs())  # through keys.FAULT_KIND/VALUE
    knee, hip, fr_hip = (JOINT_NAMES.index(j) for j in ("FL_knee", "HR_hip", "FR_hip"))
    assert not sim.driven[knee] and not sim.locked[knee] and sim.applied_torque[knee] == 0.0
    assert sim.torque_limit[hip] == pytest.approx(0.3 * robot.torque_limit[hip])
    assert sim.locked[fr_hip]
    env.close()

    genv = gym.make(ENV_ID, faults=["HR_hip=weak:0.3"], episode_seconds=0.2)
    _, info = genv.reset(seed=0)
    assert info["fault"] == ["HR_hip=weak:0.3"] and info["stuck"] == {}
    assert genv.unwrapped.sim.torque_limit[hip] == pytest.approx(0.3 * robot.torque_limit[hip])
    _, info = genv.reset(options={"faults": ["FL_knee=free"]})
    assert info["fault"] == ["FL_knee=free"] and not genv.unwrapped.sim.driven[knee]
    genv.close()


def test_random_onset_differs_per_robot_and_repeats_with_the_seed():
    from pipeline.evaluation.episodes import run_episodes

    config = EnvConfig(sim=SimConfig(settle_time=0.05), episode_seconds=1.0, onset_range=(0.2, 0.8))
    faults = [parse_stuck(["FL_knee=2.0"])] * 3
    first = [m["onset_step"] for _, m in run_episodes(make_robot("a1"), faults, config, seed=4)]
    again = [m["onset_step"] for _, m in run_episodes(make_robot("a1"), faults, config, seed=4)]
    other = [m["onset_step"] for _, m in run_episodes(make_robot("a1"), faults, config, seed=5)]
    assert first == again and first != other
    assert len(set(first)) == 3 and all(10 <= s < 40 for s in first)  # 0.2-0.8 s at 50 Hz
