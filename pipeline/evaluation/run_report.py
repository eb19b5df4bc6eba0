"""What every recipe's ``main`` does last: ``results.json`` and its figures, the logger
closed, and the console's table ending with the run folder."""

from __future__ import annotations

from pipeline.evaluation.evaluate import format_table, write_results


def finish_run(results: dict, run_dir: str, robot_name: str, name: str, log=None) -> None:
    write_results(results, run_dir, f"{robot_name}: {name}")
    if log is not None:
        log.close()
    print(format_table(results, run_dir))
