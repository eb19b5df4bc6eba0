"""The one command-line library of the project: argparse for the ``pipeline.*`` commands and the recipes.

Why argparse for both (not tyro): every bad input must end in one ``error:`` line and
exit 2. argparse's ``error`` hook is public and documented; tyro prints a boxed
message and exits, and the only way into it is its private, unstable ``_errors``
module. A recipe's config dataclass stays the one source of truth: ``parse_config``
builds the parser from its fields (types, defaults, a docstring per field as help),
and ``--preset`` is a first parse stage instead of a hand-written scan.
"""

from pipeline.cli.args import (
    BAD_INPUT,
    EXIT_BAD_INPUT,
    ArgumentParser,
    CliError,
    add_fault_args,
    add_robot_args,
    fail,
    fault_from_args,
    finite_float,
    robot_from_args,
)
from pipeline.cli.config import parse_config, run_recipe

__all__ = ["BAD_INPUT", "EXIT_BAD_INPUT", "ArgumentParser", "CliError", "add_fault_args", "add_robot_args",
           "fail", "fault_from_args", "finite_float", "parse_config", "robot_from_args", "run_recipe"]
