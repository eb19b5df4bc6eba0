"""Run one episode and write ``rollout.npz``, ``metrics.json`` and ``rollout.png``.

    python -m pipeline.rollout --policy ref-only [--robot a1|lite3] [--urdf PATH]
        [--stuck FL_knee=1.8 ...] [--fault FL_knee=free HR_hip=weak:0.3 ...] [--seconds 10]
        [--speed V] [--heading RHO] [--terrain flat|rough] [--seed N] --out DIR
        [--onset SECONDS [--onset-lock current|stated]] [--selection once|online ...]
        [--engine pybullet|mujoco]

Every angle is in the paper's convention (standing: ab 0, hip -0.9, knee 1.8).
Bad input gets one error line and exit code 2 before anything is written; the
files are written to temporary names and renamed, so none is ever half-written.
"""

from __future__ import annotations

import dataclasses
import os
import sys

import torch

from pipeline.cli import (
    BAD_INPUT,
    ArgumentParser,
    CliError,
    add_fault_args,
    add_robot_args,
    fail,
    fault_from_args,
    finite_float,
)
from pipeline.cli.args import (
    add_engine_args,
    add_onset_args,
    add_selection_args,
    add_video_args,
    check_engine,
    check_onset,
    selection_from_args,
)
from pipeline.evaluation.episodes import run_episode
from pipeline.evaluation.records import project_relative, write_outputs
from pipeline.evaluation.video import check_video_path, write_video
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import Fault
from pipeline.world.robots import LEGS, RobotSpec, make_robot
from pipeline.world.sim import TERRAINS, SimConfig

POLICIES = ("ref-only",)
MAX_SPEED = 1.5


def parse_args(argv: list[str] | None):
    parser = ArgumentParser(prog="python -m pipeline.rollout", description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", required=True,
                        help=f"{', '.join(POLICIES)} or any recipe's checkpoint "
                             "(runs/<run>/checkpoints/last.pt; with Algorithm 2 where the method has it)")
    add_robot_args(parser)
    add_fault_args(parser)
    parser.add_argument("--seconds", type=finite_float("seconds"), default=10.0)
    parser.add_argument("--speed", type=finite_float("speed"), default=0.5, help="target speed (m/s)")
    parser.add_argument("--heading", type=finite_float("heading"), default=0.0,
                        help="target direction rho (rad) relative to the start heading")
    parser.add_argument("--terrain", default="flat", choices=TERRAINS)
    parser.add_argument("--ref-leg", default="FL", choices=LEGS, help="the RAG's reference leg")
    add_onset_args(parser)
    add_selection_args(parser)
    add_engine_args(parser)
    add_video_args(parser)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True, help="output directory")
    return parser.parse_args(argv)


def validate(args) -> tuple[RobotSpec, Fault, EnvConfig]:
    if args.policy not in POLICIES and not os.path.isfile(args.policy):
        raise CliError(f"unknown policy {args.policy!r}; valid choices: {', '.join(POLICIES)} "
                       "or a checkpoint file (runs/<run>/checkpoints/last.pt)")
    robot = make_robot(args.robot, args.urdf)
    fault = fault_from_args(args, robot)
    if not 0.0 <= args.speed <= MAX_SPEED:
        raise CliError(f"speed {args.speed} m/s is out of range; valid: 0 to {MAX_SPEED} m/s")
    if not 0.0 < args.seconds <= 600.0:
        raise CliError(f"seconds {args.seconds} is out of range; valid: more than 0, at most 600")
    check_onset(args, fault)
    check_engine(args)
    check_video_path(args.video)
    if args.selection == "online" and args.policy in POLICIES:
        raise CliError(f"--selection online needs a checkpoint with a context encoder; {args.policy} has no "
                       "selection module; valid: --selection once")
    args.online = selection_from_args(args)
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise CliError(f"--out {args.out} exists and is not a directory")
    config = EnvConfig(sim=SimConfig(terrain=args.terrain, engine=args.engine), episode_seconds=args.seconds,
                       speed=args.speed, heading=args.heading, onset_seconds=args.onset,
                       onset_lock=args.onset_lock)
    return robot, fault, config


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        robot, fault, config = validate(args)
    except BAD_INPUT as err:
        return fail(err)
    torch.set_num_threads(1)
    if args.policy in POLICIES:
        data, metrics = run_episode(robot, fault, config, ref_leg=args.ref_leg, seed=args.seed)
        policy_name = args.policy
    else:
        from pipeline.evaluation.policy_rollout import run_checkpoint

        try:
            data, metrics, policy_name, config = run_checkpoint(
                args.policy, robot, fault, config, ref_leg=args.ref_leg, seed=args.seed, urdf=args.urdf,
                online=args.online)
        except BAD_INPUT as err:
            return fail(err)
    metrics.update({"policy": policy_name, "robot": robot.name, "stuck": fault.as_dict(),
                    "fault": fault.specs(),
                    "speed": config.speed, "heading": config.heading, "terrain": config.sim.terrain,
                    "seed": args.seed, "sim": dataclasses.asdict(config.sim)})
    stuck = fault.label()
    title = f"{policy_name} on {robot.name} ({stuck}), target {config.speed} m/s at {config.heading} rad"
    if args.video:
        caption = f"{policy_name}, {stuck}, {config.sim.engine}"
        metrics["video"] = write_video(args.video, data, robot, fault, caption)
        metrics["video"]["file"] = project_relative(args.video)
    write_outputs(args.out, data, metrics, title)
    dx, dy = metrics["distance"]
    print(f"{policy_name} {robot.name} [{stuck}]: MELV {metrics['MELV']:.3f} MERP {metrics['MERP']:.3f} "
          f"return {metrics['return']:.1f} steps {metrics['steps']}/{config.max_steps} "
          f"fell {metrics['fell']} distance ({dx:.2f}, {dy:.2f}) m -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
