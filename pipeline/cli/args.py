"""argparse with one-line errors (exit 2), and the flags several commands share."""

from __future__ import annotations

import argparse
import math
import sys

from pipeline.world.errors import BadInput
from pipeline.world.faults import FAULT_KINDS, Fault, check_stuck_only, parse_faults
from pipeline.world.robots import ROBOTS, RobotSpec, make_robot

EXIT_BAD_INPUT = 2


class CliError(BadInput):
    """A bad flag value or combination found by a command's own checks."""


BAD_INPUT = (BadInput,)
"""What a command catches and turns into one line and exit 2; anything else is a bug."""


def fail(err: Exception) -> int:
    print(f"error: {err}", file=sys.stderr)
    return getattr(err, "exit_code", EXIT_BAD_INPUT)


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but its own errors are one line and exit 2 like ours."""

    def error(self, message: str):  # argparse's documented hook
        print(f"error: {message}; run with --help for the valid values", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


def finite_float(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} {text!r} is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{name} {text!r} is not a finite number")
        return value

    return parse


def add_robot_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", default="a1", choices=list(ROBOTS),
                        help="robot spec (lite3 needs --urdf or LITE3_URDF)")
    parser.add_argument("--urdf", default=None, help="URDF path (required for lite3)")


def robot_from_args(args) -> RobotSpec:
    return make_robot(args.robot, args.urdf)


def add_fault_args(parser: argparse.ArgumentParser) -> None:
    """``--stuck JOINT=ANGLE ...`` and ``--fault JOINT=KIND[:VALUE] ...``. Both may repeat and
    accumulate (``--stuck FL_knee=1.8 --stuck HR_hip=-1.0`` locks both); a joint named
    twice over all of them is an error."""
    parser.add_argument("--stuck", nargs="+", action="extend", default=[], metavar="JOINT=ANGLE",
                        help="stuck joints, e.g. FL_knee=1.8 (rad, paper convention); repeatable")
    parser.add_argument("--fault", nargs="+", action="extend", default=[], metavar="JOINT=KIND[:VALUE]",
                        help=f"faults of any kind ({', '.join(FAULT_KINDS)}), e.g. FL_knee=free, "
                             "HR_hip=weak:0.3 (30%% of the torque limit), FL_knee=stuck:1.8; repeatable")


def fault_from_args(args, robot: RobotSpec | None = None) -> Fault:
    check_stuck_only(args.stuck)  # refuses --stuck FL_knee=free with a pointer to --fault
    return parse_faults([*args.stuck, *args.fault], robot)


def add_selection_args(parser: argparse.ArgumentParser, *, default: str = "once") -> None:
    """``--selection once|online`` and the online module's settings
    (``pipeline.world.online_selection``)."""
    from pipeline.world.online_selection import SELECTIONS

    parser.add_argument("--selection", default=default, choices=SELECTIONS,
                        help="once: Algorithm 2 (one reading at the start, the paper's); online: a rolling "
                             "context re-read every --every steps, the reference leg switched by hysteresis")
    add_online_args(parser)


def add_online_args(parser: argparse.ArgumentParser) -> None:
    """The online selection module's settings, defaults from ``OnlineSelectionConfig``."""
    from pipeline.world.online_selection import OnlineSelectionConfig

    defaults = OnlineSelectionConfig()
    parser.add_argument("--window", type=int, default=defaults.window, help="online: context transitions")
    parser.add_argument("--every", type=int, default=defaults.every, help="online: steps between readings")
    parser.add_argument("--confidence", type=finite_float("confidence"), default=defaults.confidence,
                        help="online: the recognizer probability that counts as reading a leg")
    parser.add_argument("--hold", type=int, default=defaults.hold,
                        help="online: readings in a row of one leg before the decision changes")
    parser.add_argument("--still-std", type=finite_float("still-std"), default=defaults.still_std,
                        help="online: a reading counts only while some joint's angle varies less than "
                             "this (rad, std over --still-window steps): a stuck joint shows; 0: no gate")
    parser.add_argument("--still-window", type=int, default=defaults.still_window,
                        help="online: steps the still-joint gate looks at")


def selection_from_args(args):
    """The ``OnlineSelectionConfig`` the flags ask for (None with ``--selection once``)."""
    return online_from_args(args) if args.selection == "online" else None


def online_from_args(args):
    """The ``OnlineSelectionConfig`` of ``add_online_args``' flags; one line for a bad one."""
    from pipeline.world.online_selection import OnlineSelectionConfig

    try:
        return OnlineSelectionConfig(window=args.window, every=args.every, confidence=args.confidence,
                                     hold=args.hold, still_std=args.still_std, still_window=args.still_window)
    except ValueError as err:
        raise CliError(str(err)) from None


def add_onset_args(parser: argparse.ArgumentParser) -> None:
    """``--onset SECONDS`` and ``--onset-lock``: a fault that strikes mid-episode."""
    from pipeline.world.sim import ONSET_LOCKS

    parser.add_argument("--onset", type=finite_float("onset"), default=None,
                        help="seconds into the episode at which the fault strikes (a stuck joint "
                             "locks where it is then); default: present from the start")
    parser.add_argument("--onset-lock", default="current", choices=ONSET_LOCKS,
                        help="at onset a stuck joint locks where it is (current) or at its stated angle")


def check_onset(args, fault: Fault) -> None:
    """One line for an onset outside the episode or without a fault."""
    if args.onset is not None and not 0.0 <= args.onset < args.seconds:
        raise CliError(f"onset {args.onset} s is out of range; valid: 0 to less than --seconds "
                       f"({args.seconds})")
    if args.onset is not None and not fault.joints:
        raise CliError("--onset needs a fault; valid: --stuck JOINT=ANGLE or --fault JOINT=KIND[:VALUE]")


def add_engine_args(parser: argparse.ArgumentParser) -> None:
    """``--engine pybullet|mujoco``: the physics engine of the sim (``pipeline.world.sim``)."""
    from pipeline.world.sim import ENGINES

    parser.add_argument("--engine", default="pybullet", choices=ENGINES,
                        help="physics engine: pybullet (training, every figure) or mujoco (sim-to-sim; "
                             "needs the sim2sim extra)")


def check_engine(args) -> None:
    """One line for MuJoCo without its package, or on a terrain it has no world for."""
    if args.engine != "mujoco":
        return
    from pipeline.world.mujoco_sim import require_mujoco

    require_mujoco()
    if getattr(args, "terrain", "flat") != "flat":
        raise CliError(f"terrain {args.terrain!r} has no MuJoCo world yet; valid: --terrain flat with "
                       "--engine mujoco")


def add_video_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--video", default=None, metavar="FILE.mp4",
                        help="also write the episode as a 50 fps video (640x360, headless; needs the "
                             "sim2sim extra)")
