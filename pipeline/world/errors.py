"""The one exception family for input a user gave: a flag, a config field, a file.

Library code raises ``BadInput`` (or a subclass) with a message that names the problem
and the valid choices; the command-line layer (``pipeline.cli``) turns it into one
``error:`` line and exit code 2. Anything else is a bug and keeps its traceback.
"""


class BadInput(ValueError):
    """Input that cannot be used; the message names the problem and the valid choices."""


class RunFailure(BadInput):
    """A run that cannot go on through no fault of its input (a collection worker died):
    reported the same way, one line, but with exit code 1."""

    exit_code = 1


class ConfigError(BadInput):
    """A recipe config field has a value outside its valid range or choices."""
