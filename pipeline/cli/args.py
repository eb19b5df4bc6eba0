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
