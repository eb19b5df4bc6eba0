"""What every recipe's ``main`` does last: ``results.json`` and its figures, the logger
closed, and the console's table ending with the run folder."""

from __future__ import annotations

import subprocess
from pathlib import Path

from pipeline.evaluation.evaluate import format_table, write_results

PROJECT = Path(__file__).resolve().parents[2]


def git_commit() -> str | None:
    """The project's commit (``+dirty`` with uncommitted changes to tracked files); None
    outside a git checkout. A fair comparison (``pipeline.evaluation.fairness``) reads it."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=PROJECT, capture_output=True, text=True,
                              timeout=10)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=PROJECT,
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty else "")


def finish_run(results: dict, run_dir: str, robot_name: str, name: str, log=None) -> None:
    results.setdefault("commit", git_commit())
    write_results(results, run_dir, f"{robot_name}: {name}")
    if log is not None:
        log.close()
    print(format_table(results, run_dir))
