"""Keep what C code prints straight to a file descriptor off the console.

PyBullet's C module prints its build time to stderr on import and a line (``argv[0]=``) to
stdout on every connect: lines no user can act on, and Python's own redirection does not see
them, so the descriptor itself is pointed at /dev/null for the call.
"""

from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def quiet_fd(fd: int):
    """Send what is written to descriptor ``fd`` (1: stdout, 2: stderr) to /dev/null meanwhile."""
    (sys.stdout if fd == 1 else sys.stderr).flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(devnull)
        os.close(saved)
