"""Shared command-line plumbing: robot flags and one-line errors with exit code 2."""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import sys

from pipeline.faults import FaultError
from pipeline.robots import ROBOTS, RobotError, RobotSpec, make_robot

EXIT_BAD_INPUT = 2


class CliError(ValueError):
    """Bad input; the message names the problem and the valid choices."""


BAD_INPUT = (CliError, FaultError, RobotError)


def check_choices(cfg, choices: dict[str, tuple[str, ...]]) -> None:
    """``CliError`` naming the first field of ``cfg`` whose value is not among its choices."""
    for field, valid in choices.items():
        if getattr(cfg, field) not in valid:
            raise CliError(f"unknown {field} {getattr(cfg, field)!r}; valid choices: {', '.join(valid)}")


def fail(err: Exception) -> int:
    print(f"error: {err}", file=sys.stderr)
    return EXIT_BAD_INPUT


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but its own errors are one line and exit 2 like ours."""

    def error(self, message: str):  # noqa: D401 - argparse's hook
        print(f"error: {message}", file=sys.stderr)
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


def preset_config(config_class: type, presets: dict[str, dict], argv: list[str]):
    """A recipe's config: ``--preset NAME`` picks the defaults, every other flag overrides them."""
    import tyro  # recipes only; the other CLIs use argparse

    preset = "quick"
    for i, arg in enumerate(argv):
        if arg.startswith("--preset"):
            preset = arg.split("=", 1)[1] if "=" in arg else (argv[i + 1] if i + 1 < len(argv) else "")
    if preset not in presets:
        raise CliError(f"unknown preset {preset!r}; valid choices: {', '.join(presets)}")
    captured = io.StringIO()
    try:
        with contextlib.redirect_stderr(captured):
            return tyro.cli(config_class, args=argv, default=config_class(preset=preset, **presets[preset]))
    except SystemExit as exit_:
        if exit_.code in (0, None):  # --help
            raise
        raise CliError(_one_line(captured.getvalue())) from None


def _one_line(tyro_error: str) -> str:
    """tyro's boxed error, reduced to its title and first line (one line, as every CLI here)."""
    lines = [ln.strip(" │╭╮╰╯─") for ln in tyro_error.splitlines()]
    lines = [ln.strip() for ln in lines if ln.strip()]
    title = next((ln for ln in lines if not ln.startswith(("For full", "Argument"))), "bad arguments")
    detail = next((ln for ln in lines[1:] if ln != title), "")
    if detail.lower().startswith(title.lower()):
        title = ""
    text = f"{title.lower()}: {detail}" if title and detail else (detail or title)
    return f"{text}; run with --help for the valid values"
