"""Regenerate the golden files of ``tests/pipeline/evaluation/test_golden.py``:

    python tests/golden/regenerate.py

Run it only when a change is meant to move these numbers, and say why in the commit: the test
fails naming the field that changed, and this command is the one way to accept the change.

* ``ref_only_cells.json``: Ref-Only (the RAG alone, deterministic) on three fixed cells, 2 s each:
  MELV, MERP, return, steps and the reference leg, to 1e-6.
* ``micro_run_fields.json``: what a micro meta-SAC run's ``results.json`` holds: its top-level
  fields, the summary's keys and the records' (split, task, case, method) cells; the learned
  numbers are left out, since they move with any change to the learner.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

CELLS = [("FL_knee", "one", "FL"), ("HR_hip", "two", "FL"), ("FR_knee", "two", "FR")]
"""(stuck joint, Fig. 3 case, reference leg) of the three Ref-Only cells."""
SECONDS = 2.0


def ref_only_cells() -> list[dict]:
    from pipeline.evaluation.episodes import run_episode
    from pipeline.world.env_config import EnvConfig
    from pipeline.world.faults import case_fault
    from pipeline.world.robots import make_robot

    robot, out = make_robot("a1"), []
    for joint, case, leg in CELLS:
        _, metrics = run_episode(robot, case_fault((joint,), case), EnvConfig(episode_seconds=SECONDS),
                                 ref_leg=leg, seed=0)
        out.append({"joint": joint, "case": case, "reference_leg": metrics["reference_leg"],
                    **{k: metrics[k] for k in ("MELV", "MERP", "return", "steps")}})
    return out


def micro_run_fields(results: dict) -> dict:
    return {"fields": sorted(results), "summary": sorted(results["summary"]),
            "cells": sorted({f"{r['split']}/{r['task']}/{r['case']}/{r['method']}"
                             for r in results["records"]})}


def micro_run() -> dict:
    from pipeline.cli import parse_config
    from recipes import meta_sac
    from tests.conftest import MICRO

    with tempfile.TemporaryDirectory() as tmp:
        argv = [*MICRO, "--runs-dir", tmp, "--run-name", "golden"]
        cfg = parse_config(meta_sac.Config, meta_sac.PRESETS, argv)
        return meta_sac.main(cfg)["results"]


def main() -> None:
    (HERE / "ref_only_cells.json").write_text(json.dumps(ref_only_cells(), indent=2) + "\n")
    (HERE / "micro_run_fields.json").write_text(json.dumps(micro_run_fields(micro_run()), indent=2) + "\n")
    print(f"wrote {HERE / 'ref_only_cells.json'} and {HERE / 'micro_run_fields.json'}")


if __name__ == "__main__":
    main()
