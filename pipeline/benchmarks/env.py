"""The env benchmark: a bare numpy-sim loop against the full TorchRL env, interleaved rounds, best
of each kept; control steps/s and their ratio (target at least 0.85)."""

from __future__ import annotations

import dataclasses
import time

import torch

from pipeline.envs.stack import make_env, make_gait
from pipeline.world import keys
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import Fault
from pipeline.world.robots import make_robot
from pipeline.world.sim import SimConfig, make_sim


def _bare(robot, config: EnvConfig, steps: int, num_envs: int) -> float:
    sims = [make_sim(robot, config.sim, seed=i) for i in range(num_envs)]
    gaits = [make_gait(robot, config) for _ in range(num_envs)]
    for sim, gait in zip(sims, gaits):
        sim.reset(target_vel=config.target_vel)
        gait.reset()
    start = time.perf_counter()
    for _ in range(steps):
        for sim, gait in zip(sims, gaits):
            out = sim.step(gait.command())
            gait.update(out[keys.FOOT_CONTACT])
            if out["fell"]:
                sim.reset(target_vel=config.target_vel)
                gait.reset()
    elapsed = time.perf_counter() - start
    for sim in sims:
        sim.close()
    return steps * num_envs / elapsed


def _torchrl(robot, config: EnvConfig, steps: int, num_envs: int) -> float:
    # FaultInjection stays in the stack but locks nothing, so both sides simulate the same robot.
    env = make_env(robot, config, fault=Fault(), num_envs=num_envs)
    zero = torch.zeros(num_envs, 12)

    def policy(td):
        return td.set(keys.ACTION, zero)

    env.rollout(3, policy)  # warm up spec caches
    td = env.reset()  # resets are outside the timing, as in the bare loop
    start = time.perf_counter()
    env.rollout(steps, policy, break_when_any_done=False, auto_reset=False, tensordict=td)
    elapsed = time.perf_counter() - start
    env.close()
    return steps * num_envs / elapsed


def bench_env(args, robot) -> dict:
    torch.set_num_threads(1)
    engine = getattr(args, "engine", "pybullet")
    config = EnvConfig(sim=SimConfig(engine=engine))
    rows = []
    for n in args.num_envs:
        bare, full = [], []
        for _ in range(args.rounds):
            bare.append(_bare(robot, config, args.steps, n))
            full.append(_torchrl(robot, config, args.steps, n))
        row = {"num_envs": n, "bare_steps_per_s": max(bare), "torchrl_steps_per_s": max(full),
               "ratio": max(full) / max(bare), "bare_all": bare, "torchrl_all": full}
        rows.append(row)
        print(f"robot {robot.name}, {n} robot(s) per env: bare {engine}+gait "
              f"{row['bare_steps_per_s']:.1f} steps/s, TorchRL env {row['torchrl_steps_per_s']:.1f} "
              f"steps/s, ratio {row['ratio']:.3f} (target >= 0.85)", flush=True)
    out = {"robot": robot.name, "engine": engine, "steps_per_round": args.steps, "rounds": args.rounds,
           "sim_hz": config.sim.sim_hz, "action_repeat": config.sim.action_repeat, "rows": rows}
    if robot.name != "a1":
        out["vs_a1"] = against_a1(robot, config, args.steps, args.rounds)
    if engine != "pybullet":
        out["vs_pybullet"] = against_pybullet(robot, config, args.steps, args.rounds)
    return out


def against_pybullet(robot, config: EnvConfig, steps: int, rounds: int) -> dict:
    """The bare loop (one robot, the RAG's gait) on ``config``'s engine and on PyBullet,
    interleaved: control steps/s of each and the engine's cost relative to PyBullet's."""
    engine = config.sim.engine
    pybullet = dataclasses.replace(config, sim=dataclasses.replace(config.sim, engine="pybullet"))
    sides = {engine: [], "pybullet": []}
    for _ in range(rounds):
        for name, cfg in ((engine, config), ("pybullet", pybullet)):
            sides[name].append(_bare(robot, cfg, steps, 1))
    best = {k: max(v) for k, v in sides.items()}
    cost = best["pybullet"] / best[engine]  # time per step relative to PyBullet's
    print(f"bare loop, control steps/s: {engine} {best[engine]:.0f}, pybullet {best['pybullet']:.0f}; "
          f"a {engine} step costs {cost:.2f}x a PyBullet step", flush=True)
    return {"steps_per_s": best, "all": sides, "step_cost_vs_pybullet": cost}


def against_a1(robot, config: EnvConfig, steps: int, rounds: int) -> dict:
    """The bare loop of ``robot`` and of the A1, interleaved, one robot each: sim steps/s and ratio."""
    a1 = make_robot("a1")
    sides = {robot.name: [], "a1": []}
    for _ in range(rounds):
        for name, spec in ((robot.name, robot), ("a1", a1)):
            sides[name].append(_bare(spec, config, steps, 1) * config.sim.action_repeat)
    best = {k: max(v) for k, v in sides.items()}
    ratio = best[robot.name] / best["a1"]
    print(f"bare PyBullet+gait, sim steps/s: {robot.name} {best[robot.name]:.0f}, a1 {best['a1']:.0f}, "
          f"ratio {ratio:.2f} (target >= 0.6)", flush=True)
    return {"sim_steps_per_s": best, "all": sides, "ratio": ratio}
