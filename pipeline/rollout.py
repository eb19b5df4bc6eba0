"""Run one episode and write ``rollout.npz``, ``metrics.json`` and ``rollout.png``.

    python -m pipeline.rollout --policy ref-only [--robot a1|lite3] [--urdf PATH]
        [--stuck FL_knee=1.8 ...] [--seconds 10] [--speed V] [--heading RHO]
        [--terrain flat|rough] [--seed N] --out DIR

Every angle is in the paper's convention (standing: ab 0, hip -0.9, knee 1.8).
Bad input gets one error line and exit code 2 before anything is written; the
files are written to temporary names and renamed, so none is ever half-written.
"""

from __future__ import annotations

import dataclasses
import os
import sys

import numpy as np
import torch
from torchrl.envs.utils import step_mdp

from pipeline import keys
from pipeline.cli import BAD_INPUT, ArgumentParser, CliError, add_robot_args, fail, finite_float
from pipeline.env import EnvConfig
from pipeline.episode import STEP_ARRAYS, episode_record, write_outputs
from pipeline.faults import Fault, parse_stuck
from pipeline.make_env import make_env
from pipeline.robots import LEGS, RobotSpec, make_robot
from pipeline.sim import TERRAINS, SimConfig

POLICIES = ("ref-only",)
MAX_SPEED = 1.5


def parse_args(argv: list[str] | None):
    parser = ArgumentParser(prog="python -m pipeline.rollout", description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", required=True,
                        help=f"{', '.join(POLICIES)} or a meta-SAC checkpoint (Ref+MetaRL with adaptation)")
    add_robot_args(parser)
    parser.add_argument("--stuck", nargs="*", default=[], metavar="JOINT=ANGLE",
                        help="stuck joints, e.g. FL_knee=1.8 (rad, paper convention)")
    parser.add_argument("--seconds", type=finite_float("seconds"), default=10.0)
    parser.add_argument("--speed", type=finite_float("speed"), default=0.5, help="target speed (m/s)")
    parser.add_argument("--heading", type=finite_float("heading"), default=0.0,
                        help="target direction rho (rad) relative to the start heading")
    parser.add_argument("--terrain", default="flat", choices=TERRAINS)
    parser.add_argument("--ref-leg", default="FL", choices=LEGS, help="the RAG's reference leg")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True, help="output directory")
    return parser.parse_args(argv)


def validate(args) -> tuple[RobotSpec, Fault, EnvConfig]:
    if args.policy not in POLICIES and not os.path.isfile(args.policy):
        raise CliError(f"unknown policy {args.policy!r}; valid choices: {', '.join(POLICIES)} "
                       "or a checkpoint file (runs/<run>/checkpoints/last.pt)")
    robot = make_robot(args.robot, args.urdf)
    fault = parse_stuck(args.stuck, robot)
    if not 0.0 <= args.speed <= MAX_SPEED:
        raise CliError(f"speed {args.speed} m/s is out of range; valid: 0 to {MAX_SPEED} m/s")
    if not 0.0 < args.seconds <= 600.0:
        raise CliError(f"seconds {args.seconds} is out of range; valid: more than 0, at most 600")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise CliError(f"--out {args.out} exists and is not a directory")
    config = EnvConfig(sim=SimConfig(terrain=args.terrain), episode_seconds=args.seconds,
                       speed=args.speed, heading=args.heading)
    return robot, fault, config


class RefOnly:
    """The RAG alone: a zero residual (the paper's lower bound)."""

    name = "ref-only"

    def reset(self, env) -> None:
        pass

    def act(self, td):
        return td.set(keys.ACTION, torch.zeros(*td.batch_size, 12))

    def observe(self, td, env) -> None:
        pass

    def summary(self) -> list[dict]:
        return []


def run_episodes(robot: RobotSpec, faults: list[Fault], config: EnvConfig, *, ref_leg: str = "FL",
                 seed: int = 0, controller=None, residual: str = "joint",
                 residual_bound: float = 0.3) -> list[tuple[dict[str, np.ndarray], dict]]:
    """One episode per fault, all robots stepped together in one batched env.

    ``controller`` has ``reset(env)``, ``act(td)``, ``observe(td, env)`` and
    ``summary()`` (a list with one dict per robot); without one, Ref-Only. The loop
    is written out (not ``env.rollout``) so that a controller sees every
    transition, as Algorithm 2's adaptation needs. A robot's episode ends at its
    first ``done``; the others go on.
    """
    torch.manual_seed(seed)
    controller = controller or RefOnly()
    n = len(faults)
    env = make_env(robot, config, fault=list(faults), ref_leg=ref_leg, num_envs=n, seed=seed,
                   residual=residual, residual_bound=residual_bound)
    env.set_seed(seed)
    controller.reset(env)
    td, steps_td = env.reset(), []
    ended = torch.zeros(n, dtype=torch.bool)
    for _ in range(config.max_steps):
        td = env.step(controller.act(td))
        controller.observe(td, env)
        steps_td.append(td)
        ended |= td["next", "done"].reshape(n)
        if ended.all():
            break
        td = step_mdp(td)
    legs = getattr(env.transform[-1], "reference_legs", [None] * n)  # None: no RAG (NoRef)
    env.close()
    history = torch.stack(steps_td, -1)
    summaries = controller.summary() or [{}] * n
    results = []
    for i in range(n):
        done = history["next", "done"][i].reshape(-1)
        steps = int(done.nonzero()[0, 0]) + 1 if done.any() else done.numel()
        data, metrics = _episode(history[i, :steps], faults[i], config)
        metrics["reference_leg"] = legs[i]
        if summaries[i]:
            metrics["adaptation"] = summaries[i]
        results.append((data, metrics))
    return results


def run_episode(robot: RobotSpec, fault: Fault, config: EnvConfig,
                **kwargs) -> tuple[dict[str, np.ndarray], dict]:
    """One robot, one episode (see ``run_episodes`` for the keyword arguments)."""
    return run_episodes(robot, [fault], config, **kwargs)[0]


def _episode(td, fault: Fault, config: EnvConfig) -> tuple[dict[str, np.ndarray], dict]:
    """The rollout arrays and metrics of one robot's episode, ``td`` of shape [steps]."""
    nxt = td["next"]
    arrays = {name: nxt[key].numpy() for name, key in STEP_ARRAYS.items()}
    arrays.update(q_ref=td[keys.Q_REF].numpy(), reward=nxt[keys.REWARD].numpy()[:, 0],
                  done=nxt["done"].numpy()[:, 0], terminated=nxt["terminated"].numpy()[:, 0],
                  sim_unstable=nxt[keys.UNSTABLE].numpy()[:, 0])
    return episode_record(arrays, td[keys.BASE_POS][0].numpy(), fault, config)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        robot, fault, config = validate(args)
    except BAD_INPUT as err:
        return fail(err)
    controller, residual = None, {}
    if args.policy not in POLICIES:
        from pipeline.adaptation import Adaptive
        from pipeline.run import agent_from_checkpoint

        try:
            agent, _, spec = agent_from_checkpoint(args.policy, urdf=args.urdf)
        except BAD_INPUT as err:
            return fail(err)
        method = spec.method_kwargs()
        controller = Adaptive(agent, adapt_steps=spec.adapt_steps, use_context=method["use_context"],
                              true_legs=[fault.injured_legs[0] if fault.joints else None])
        residual = {"residual": method["residual"], "residual_bound": method["residual_bound"]}
        sim = dataclasses.replace(config.sim, command_ramp=spec.command_ramp)  # as it was trained
        config = dataclasses.replace(config, sim=sim)
    torch.set_num_threads(1)
    data, metrics = run_episode(robot, fault, config, ref_leg=args.ref_leg, seed=args.seed,
                                controller=controller, **residual)
    policy_name = args.policy if controller is None else method["method"]
    if controller is not None:
        metrics["checkpoint"] = args.policy
    metrics.update({"policy": policy_name, "robot": robot.name, "stuck": fault.as_dict(),
                    "speed": config.speed, "heading": config.heading, "terrain": config.sim.terrain,
                    "seed": args.seed, "sim": dataclasses.asdict(config.sim)})
    stuck = ", ".join(f"{j}={a:g}" for j, a in fault.as_dict().items()) or "healthy"
    title = f"{policy_name} on {robot.name} ({stuck}), target {config.speed} m/s at {config.heading} rad"
    write_outputs(args.out, data, metrics, title)
    dx, dy = metrics["distance"]
    print(f"{policy_name} {robot.name} [{stuck}]: MELV {metrics['MELV']:.3f} MERP {metrics['MERP']:.3f} "
          f"return {metrics['return']:.1f} steps {metrics['steps']}/{config.max_steps} "
          f"fell {metrics['fell']} distance ({dx:.2f}, {dy:.2f}) m -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
