"""Sim-to-sim: Ref-Only and an exported policy on Fig. 3's cells in PyBullet and in MuJoCo
(``python -m pipeline.sim2sim``).

The policy runs through the deploy loop (``pipeline.deployment.loop``: ONNX graphs, sensor
noise, the Butterworth filter, the ramp to the motor rate, Algorithm 2), unchanged between the
engines; only ``SimConfig.engine`` differs. Ref-Only (the RAG alone, deterministic) runs one
episode per cell and engine. The table reports MELV and MERP per cell and engine and the
ratio MuJoCo / PyBullet.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pipeline.deployment.loop import OnnxPolicy, run_deploy
from pipeline.evaluation.episodes import run_episodes
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import CASES, FORWARD_TEST, FORWARD_TRAIN, Fault, case_fault, task_leg
from pipeline.world.sim import ENGINES, SimConfig

SPLITS = {"train": FORWARD_TRAIN, "test": FORWARD_TEST}
"""Fig. 3's tasks: trained on FL/FR, tested on HL/HR; each at both cases (16 cells)."""


def sim2sim(policy: OnnxPolicy, robot, *, seeds=(0, 1, 2), seconds: float = 10.0, engines=ENGINES,
            progress=None) -> dict:
    """Every cell x engine: Ref-Only once, the policy per seed; records and the per-cell table."""
    cells = [(split, task, case) for split, tasks in SPLITS.items() for task in tasks for case in CASES]
    faults = [case_fault(task, case) for _, task, case in cells]
    base = EnvConfig(episode_seconds=seconds, speed=policy.config["speed"], heading=policy.config["heading"])
    records = []
    for engine in engines:
        config = dataclasses.replace(base, sim=SimConfig(engine=engine))
        ref_cells = [*cells, ("healthy", "none", "-")]  # and a healthy robot, for the gait itself
        out = run_episodes(robot, [*faults, Fault()], config, seed=0)
        for (split, task, case), (_, m) in zip(ref_cells, out):
            records.append({"engine": engine, "method": "Ref-Only", "split": split, "task": task,
                            "case": case, "seed": None, "MELV": m["MELV"], "MERP": m["MERP"],
                            "fell": m["fell"]})
        for seed in seeds:
            for (split, task, case), fault in zip(cells, faults):
                _, m = run_deploy(policy, robot, fault, config, seed=seed, true_leg=task_leg(task))
                records.append({"engine": engine, "method": "policy", "split": split, "task": task,
                                "case": case, "seed": seed, "MELV": m["MELV"], "MERP": m["MERP"],
                                "fell": m["fell"]})
                if progress is not None:
                    progress.update(1)
    return {"records": records, "table": table(records), "seeds": list(seeds), "seconds": seconds,
            "engines": list(engines)}


def table(records: list[dict]) -> list[dict]:
    """One row per cell and method: MELV / MERP per engine (mean over seeds), the ratio, falls."""
    rows = []
    keys = list(dict.fromkeys((r["split"], r["task"], r["case"], r["method"]) for r in records))
    for split, task, case, method in keys:
        row = {"split": split, "task": task, "case": case, "method": method}
        for engine in ENGINES:
            mine = [r for r in records if (r["split"], r["task"], r["case"], r["method"], r["engine"])
                    == (split, task, case, method, engine)]
            if mine:
                row[engine] = {"MELV": float(np.mean([r["MELV"] for r in mine])),
                               "MERP": float(np.mean([r["MERP"] for r in mine])),
                               "falls": int(sum(r["fell"] for r in mine)), "episodes": len(mine)}
        if "pybullet" in row and "mujoco" in row:
            pb, mj = row["pybullet"]["MELV"], row["mujoco"]["MELV"]
            row["MELV_ratio"] = mj / pb if abs(pb) > 1e-9 else None
        rows.append(row)
    return rows


def summary(result: dict) -> dict:
    """The issue's checks: Ref-Only's healthy-like cells, falls only in MuJoCo, and the policy
    against Ref-Only in MuJoCo on the test cells."""
    rows = result["table"]

    def cell(method, split=None):
        return [r for r in rows if r["method"] == method and (split is None or r["split"] == split)]

    ref = {(r["task"], r["case"]): r for r in cell("Ref-Only")}
    pol = {(r["task"], r["case"]): r for r in cell("policy")}
    healthy = ref.pop(("none", "-"))
    mujoco_only_falls = [f"{t} ({c})" for (t, c), r in ref.items()
                         if r["mujoco"]["falls"] and not r["pybullet"]["falls"]]
    test = [(k, r) for k, r in pol.items() if r["split"] == "test"]
    beats = [f"{t} ({c})" for (t, c), r in test if r["mujoco"]["MELV"] > ref[(t, c)]["mujoco"]["MELV"]]
    return {"healthy_ref_only_MELV": {e: healthy[e]["MELV"] for e in ENGINES},
            "healthy_ratio": healthy["MELV_ratio"],
            "ref_only_falls_in_mujoco_only": mujoco_only_falls,
            "policy_beats_ref_only_in_mujoco_test_cells": beats, "test_cells": len(test),
            "mean_MELV": {f"{m}/{e}": float(np.mean([r[e]["MELV"] for r in rows_ if r["split"] != "healthy"]))
                          for m, rows_ in (("Ref-Only", cell("Ref-Only")), ("policy", cell("policy")))
                          for e in ENGINES if rows_}}
