"""Run exported ONNX graphs on the PyBullet robot, as on hardware (section IV-F). No torch.

    python -m pipeline.deploy --onnx DIR [--stuck FL_knee=1.8 ...] [--seconds 20]
        [--sim-hz 1000] [--filter-order 2] [--cutoff-hz 20] [--no-filter] [--no-interpolation]
        [--no-noise] [--no-adapt] [--seed N] --out OUT
        [--onset SECONDS [--onset-lock current|stated]] [--selection once|online ...]
        [--engine pybullet|mujoco] [--realtime [--no-priority]]

Each 50 Hz step: the RAG's reference, the ONNX actor's residual on the noisy state
and z, the causal Butterworth filter on the residual, linear interpolation of the
command to the motor rate, PD at that rate. Algorithm 2 runs online: reference leg
FL and z = 0 (the prior's mean) for ``adapt_steps`` steps, then the encoder's z from
that context, the recognizer's injured leg and a switch to a reference leg it spares.
``--selection online`` runs the online selection module instead (a rolling context re-read
every few steps, the reference leg switched by hysteresis: ``pipeline.world.online_selection``),
for faults that strike mid-episode (``--onset``).
Writes the same ``rollout.npz`` / ``metrics.json`` / ``rollout.png`` as
``pipeline.rollout``. ``--realtime`` runs each step at its 50 Hz release on the wall clock, with
a real-time scheduling class where the OS allows, and adds each step's compute time, wake-up
lateness and missed 20 ms deadlines to ``metrics.json`` (``realtime``).
"""

from __future__ import annotations

import os
import sys

from pipeline.cli import (
    BAD_INPUT,
    ArgumentParser,
    CliError,
    add_fault_args,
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
from pipeline.deployment.loop import CONTROL_HZ, OnnxPolicy, check_selection, run_deploy
from pipeline.deployment.realtime import RealtimeClock, raise_priority
from pipeline.evaluation.records import project_relative, write_outputs
from pipeline.evaluation.video import check_video_path, write_video
from pipeline.world.command_filter import FilterConfig
from pipeline.world.env_config import EnvConfig
from pipeline.world.robots import JOINT_NAMES, make_robot
from pipeline.world.sim import SimConfig


def parse_args(argv):
    parser = ArgumentParser(prog="python -m pipeline.deploy", description=__doc__.split("\n\n")[0])
    parser.add_argument("--onnx", required=True, help="a directory written by pipeline.export")
    parser.add_argument("--urdf", default=None, help="the robot's URDF, for robots that do not ship one")
    add_fault_args(parser)
    parser.add_argument("--seconds", type=finite_float("seconds"), default=20.0)
    parser.add_argument("--sim-hz", type=int, default=1000, help="motor / simulator rate (a multiple of 50)")
    parser.add_argument("--filter-order", type=int, default=FilterConfig.order)
    parser.add_argument("--cutoff-hz", type=finite_float("cutoff-hz"), default=FilterConfig.cutoff_hz)
    parser.add_argument("--no-filter", action="store_true", help="send the actor's residual unfiltered")
    parser.add_argument("--no-interpolation", action="store_true",
                        help="hold each command over the motor substeps instead of ramping to it")
    parser.add_argument("--no-noise", action="store_true", help="no Table III sensor noise")
    parser.add_argument("--no-adapt", action="store_true", help="keep z = 0 and the reference leg FL")
    add_onset_args(parser)
    add_selection_args(parser)
    add_engine_args(parser)
    add_video_args(parser)
    parser.add_argument("--realtime", action="store_true",
                        help="run at 50 Hz on the wall clock and report compute time, jitter and missed "
                             "deadlines (pipeline/deployment/realtime.py)")
    parser.add_argument("--no-priority", action="store_true",
                        help="with --realtime: keep the default scheduling (what the real-time class buys)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True, help="output directory")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        if args.no_priority and not args.realtime:
            raise CliError("--no-priority sets the scheduling of --realtime; valid: both, or neither")
        if args.sim_hz < CONTROL_HZ or args.sim_hz % int(CONTROL_HZ):
            raise CliError(f"--sim-hz {args.sim_hz} is not a multiple of the {CONTROL_HZ:g} Hz control rate; "
                           "valid: 50, 100, ..., e.g. 500, 1000, 2000")
        if not 0.0 < args.seconds <= 600.0:
            raise CliError(f"seconds {args.seconds} is out of range; valid: more than 0, at most 600")
        if os.path.exists(args.out) and not os.path.isdir(args.out):
            raise CliError(f"--out {args.out} exists and is not a directory")
        filter_config = FilterConfig(order=args.filter_order, cutoff_hz=args.cutoff_hz,
                                     enabled=not args.no_filter)
        try:
            filter_config.validate(CONTROL_HZ)
        except ValueError as err:
            raise CliError(str(err)) from None
        policy = OnnxPolicy(args.onnx)
        robot = make_robot(policy.config["robot"], args.urdf)
        fault = fault_from_args(args, robot)
        check_onset(args, fault)
        check_engine(args)
        check_video_path(args.video)
        if args.no_adapt and args.selection == "online":
            raise CliError("--no-adapt keeps z = 0 and the leg FL, --selection online reads them; valid: one")
        online = selection_from_args(args)
        check_selection(policy, online)
    except BAD_INPUT as err:
        return fail(err)
    sim = SimConfig(sim_hz=float(args.sim_hz), action_repeat=int(args.sim_hz // CONTROL_HZ),
                    engine=args.engine)
    env_config = EnvConfig(sim=sim, episode_seconds=args.seconds, speed=policy.config["speed"],
                           heading=policy.config["heading"], onset_seconds=args.onset,
                           onset_lock=args.onset_lock)
    clock, scheduling = None, None
    if args.realtime:
        scheduling = "SCHED_OTHER (default, --no-priority)" if args.no_priority else raise_priority()
        clock = RealtimeClock(CONTROL_HZ)
    data, metrics = run_deploy(policy, robot, fault, env_config, seed=args.seed, filter_config=filter_config,
                               interpolation=not args.no_interpolation, noise=not args.no_noise,
                               adapt=not args.no_adapt, online=online,
                               true_leg=fault.injured_legs[0] if fault.joints else None, clock=clock)
    if clock is not None:
        metrics["realtime"]["scheduling"] = scheduling
    metrics.update({"policy": "onnx", "onnx_dir": project_relative(args.onnx), "robot": robot.name,
                    "stuck": fault.as_dict(), "fault": fault.specs(), "speed": env_config.speed,
                    "heading": env_config.heading,
                    "seed": args.seed, "sim_hz": args.sim_hz, "control_hz": CONTROL_HZ, "engine": args.engine,
                    "filter": {"order": filter_config.order, "cutoff_hz": filter_config.cutoff_hz,
                               "enabled": filter_config.enabled},
                    "interpolation": not args.no_interpolation,
                    "observation_noise": not args.no_noise, "joint_names": list(JOINT_NAMES)})
    stuck = fault.label()
    if args.video:
        caption = f"ONNX {policy.config.get('method', 'policy')}, {stuck}, {args.engine}"
        metrics["video"] = write_video(args.video, data, robot, fault, caption)
        metrics["video"]["file"] = project_relative(args.video)
    write_outputs(args.out, data, metrics, f"ONNX deploy on {robot.name} ({stuck}), {args.sim_hz} Hz motors")
    adapt = metrics.get("adaptation")
    if adapt and adapt.get("selection") == "online":
        legs = (f" online: decided {adapt['decided_leg']} ({adapt['switches']} switches) -> reference "
                f"{adapt['reference_leg']}")
    else:
        legs = f" predicted {adapt['predicted_leg']} -> reference {adapt['reference_leg']}" if adapt else ""
    print(f"onnx {robot.name} [{stuck}]: MELV {metrics['MELV']:.3f} MERP {metrics['MERP']:.3f} "
          f"steps {metrics['steps']}/{env_config.max_steps} fell {metrics['fell']}{legs} -> {args.out}")
    if clock is not None:
        rt = metrics["realtime"]
        print(f"realtime ({scheduling}): {rt['missed_deadlines']} of {rt['steps']} {rt['period_ms']:g} ms "
              f"deadlines missed; control step p50 {rt['control_ms']['p50']:.3f} ms, p99 "
              f"{rt['control_ms']['p99']:.3f} ms; whole step p99 {rt['step_ms']['p99']:.3f} ms; wake-up "
              f"lateness p99 {rt['wake_lateness_ms']['p99']:.3f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
