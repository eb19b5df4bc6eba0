"""The comparison over training seeds behind ``python -m pipeline.compare``: reading run folders,
aggregating per method, task, split and case (median, min, max over seeds), ``summary.md``,
``inference.md``, ``costs.md`` (wall time per run and method), drawing every registered
figure, and training the recipes (``train_all``, which skips finished runs and resumes killed
ones from their last checkpoint)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
from tqdm import tqdm

from pipeline.evaluation.evaluate import BASELINE, evaluated_splits
from pipeline.evaluation.fairness import describe_mixed
from pipeline.evaluation.figures import FIGURES, Comparison
from pipeline.evaluation.methods import by_recipe, method_order
from pipeline.evaluation.records import ROOT, project_relative
from pipeline.learn.runspec import RunSpec
from pipeline.learn.tasks import VALIDATION
from pipeline.world.errors import BadInput


def load_run(path: str) -> dict:
    files = {name: os.path.join(path, name) for name in ("config.json", "results.json")}
    for name, file in files.items():
        if not os.path.isfile(file):
            raise BadInput(f"run {path} has no {name}; valid: a folder written by a recipe in recipes/")
    try:
        with open(files["config.json"]) as f:
            config = json.load(f)
        with open(files["results.json"]) as f:
            results = json.load(f)
    except ValueError as err:
        raise BadInput(f"run {path}: unreadable JSON ({err})") from None
    method = results.get("method") or RunSpec(config).method  # RunSpec: old runs' label
    return {"path": path, "name": os.path.basename(os.path.normpath(path)), "config": config,
            "results": results, "method": method}


def _key(r: dict) -> tuple:
    return r["split"], r["task"], r["case"]


def aggregate(runs: list[dict]) -> dict:
    """Per (method, split, task, case): the runs' values (each the mean over its eval seeds)."""
    values: dict[tuple, dict[str, list]] = {}
    by_method: dict[str, list[str]] = {}
    eval_seeds: dict[str, set[int]] = {}  # evaluation episodes per cell, per method
    # Ref-Only is deterministic and every run carries its rows: take them from a
    # ref_only run if there is one, else from the first run, and only once.
    own_baseline = any(run["method"] == BASELINE for run in runs)
    baseline_from = None if own_baseline else runs[0]["name"]
    for run in runs:
        by_method.setdefault(run["method"], []).append(run["name"])
        for r in run["results"]["records"]:
            baseline_row = r["method"] == BASELINE and run["name"] == baseline_from
            if r["method"] != run["method"] and not baseline_row:
                continue
            slot = values.setdefault((r["method"], *_key(r)), {"MELV": [], "MERP": [], "runs": []})
            slot["MELV"].append(r["MELV"])
            slot["MERP"].append(r["MERP"])
            slot["runs"].append(run["name"])
            eval_seeds.setdefault(r["method"], set()).add(int(r.get("seeds", 1)))
    if baseline_from is not None:
        by_method.setdefault(BASELINE, [baseline_from])
    records = []
    for (method, split, task, case), v in values.items():
        rec = {"method": method, "split": split, "task": task, "case": case, "seeds": len(v["MELV"]),
               "runs": v["runs"]}
        for m in ("MELV", "MERP"):
            arr = np.asarray(v[m])
            rec.update({m: float(np.median(arr)), f"{m}_min": float(arr.min()), f"{m}_max": float(arr.max()),
                        f"{m}_values": [float(x) for x in arr]})
        records.append(rec)
    all_keys = {(r["split"], r["task"], r["case"]) for r in records}
    missing = {}
    for method in by_method:
        have = {_key(r) for r in records if r["method"] == method}
        gaps = sorted(all_keys - have)
        if gaps:
            missing[method] = [f"{s}/{t}/{c}" for s, t, c in gaps]
    summary = {}
    for method in by_method:
        for split in sorted({r["split"] for r in records}):
            sel = [r for r in records if r["method"] == method and r["split"] == split]
            if sel:
                summary.setdefault(method, {})[split] = {
                    "MELV_mean_of_medians": float(np.mean([r["MELV"] for r in sel])),
                    "MERP_mean_of_medians": float(np.mean([r["MERP"] for r in sel])),
                    "cells": len(sel), **_per_run_means(sel)}
    return {"methods": list(by_method), "runs": by_method, "records": records, "summary": summary,
            "missing": missing, "eval_seeds": {m: sorted(s) for m, s in eval_seeds.items()}}


def _per_run_means(records: list[dict]) -> dict:
    """Each run's mean over the cells (its seed-to-seed spread), for MELV and MERP."""
    out = {}
    for m in ("MELV", "MERP"):
        per_run: dict[str, list[float]] = {}
        for r in records:
            for run, value in zip(r["runs"], r[f"{m}_values"]):
                per_run.setdefault(run, []).append(value)
        out[f"{m}_per_run"] = {run: float(np.mean(v)) for run, v in per_run.items()}
    return out


def metric_cell(split_summary: dict | None, metric: str) -> str:
    """The mean over cells of each cell's median and, in brackets, the lowest and highest
    single-run mean (seed spread); '-' for a split the method lacks."""
    if split_summary is None:
        return "-"
    runs = list(split_summary[f"{metric}_per_run"].values())
    spread = f" [{min(runs):.3f}, {max(runs):.3f}]" if len(runs) > 1 else ""
    return f"{split_summary[f'{metric}_mean_of_medians']:.3f}{spread}"


def summary_markdown(result: dict) -> str:
    """The headline table: per method, its runs and evaluation seeds per cell, and per split
    the mean over cells of each cell's median, in brackets the lowest and highest single-run
    mean (seed spread); then MELV by the stuck joint's type over all tasks."""
    splits = [s for s in evaluated_splits(result) if any(s in v for v in result["summary"].values())]
    head = " | ".join(f"{s} {m}" for s in splits for m in ("MELV", "MERP"))
    lines = [f"| method | runs | eval seeds | {head} |", "|---|---|---|" + "---|" * (2 * len(splits))]
    order = method_order(result["summary"])
    for method in order:
        by_split = result["summary"][method]
        cells = []
        for split in splits:
            v = by_split.get(split)
            cells += [metric_cell(v, m) for m in ("MELV", "MERP")]
        # Evaluation episodes per cell and run (Ref-Only is deterministic: 1); a method evaluated
        # on fewer seeds than the others shows it here, never silently.
        seeds = "/".join(map(str, result.get("eval_seeds", {}).get(method, []))) or "-"
        lines.append(f"| {method} | {len(result['runs'][method])} | {seeds} | {' | '.join(cells)} |")
    lines += ["", "| method | hip-stuck MELV | knee-stuck MELV |", "|---|---|---|"]
    for method in order:
        by_type = [np.mean([r["MELV"] for r in result["records"] if r["method"] == method
                            and r["task"].endswith(joint)] or [np.nan]) for joint in ("_hip", "_knee")]
        lines.append(f"| {method} | {by_type[0]:.3f} | {by_type[1]:.3f} |")
    for name, values in sorted(result.get("mixed_settings", {}).items()):  # --allow-mixed
        lines += ["", describe_mixed(name, values)]
    return "\n".join(lines) + "\n"


def _splits_and_cases(runs: list[dict]) -> tuple[dict, dict, dict | None]:
    """Fig. 3's splits and cases over the runs, and their validation split (None when no run has
    one: runs from before it report none, and a comparison mixing both reports it for those that do)."""
    splits, cases, validation = {}, {}, None
    for run in runs:
        for split, tasks in run["results"]["splits"].items():
            splits.setdefault(split, [])
            splits[split] += [t for t in tasks if t not in splits[split]]
        cases.update(run["results"]["cases"])
        if VALIDATION in run["results"]:
            validation = validation or {"tasks": [], "cases": {}}
            own = run["results"][VALIDATION]
            validation["tasks"] += [t for t in own["tasks"] if t not in validation["tasks"]]
            validation["cases"].update(own["cases"])
    return splits, cases, validation


def run_name(recipe: str, preset: str, seed: int) -> str:
    """A comparison run's folder name; finished and resumable runs are found by it."""
    return f"{recipe}__{preset}__seed{seed}"


def job_command(recipe: str, seed: int, preset: str, runs_dir: str, extra: list[str],
                threads: int = 0, name: str | None = None) -> list[str]:
    """The command that trains one recipe at one seed (into ``runs_dir/name``, by default
    ``run_name``), with ``threads`` torch threads and the sync collector (0: the recipe's
    defaults); resumes from the run's last checkpoint when an earlier, killed attempt left one."""
    name = name or run_name(recipe, preset, seed)
    # By module name (from ROOT), as the method registry imports it: no path into recipes/.
    cmd = [sys.executable, "-m", f"recipes.{recipe}", "--preset", preset,
           "--seed", str(seed), "--run-name", name, "--runs-dir", runs_dir, *extra]
    method = by_recipe().get(recipe)
    if method is None or method.checkpoint_format is not None:  # a method that learns (not Ref-Only)
        # Runs that share the cores collect in their own process: a worker each would
        # oversubscribe them (the recipes' default, multiprocess, is for one run at a time).
        cmd += ["--logger", "csv"]
        if threads:
            cmd += ["--torch-threads", str(threads), "--collector", "sync"]
        checkpoint = os.path.join(runs_dir, name, "checkpoints", "last.pt")
        if os.path.isfile(checkpoint):
            cmd += ["--resume", checkpoint]
    return cmd


def train_all(recipes, seeds, preset: str, parallel: int, runs_dir: str, extra: list[str]) -> list[str]:
    """Run each recipe for each seed (skipping finished runs); returns the run folders.

    Seed-major order: every method's first seed comes before any second seed, so a
    comparison cut short still covers every method."""
    jobs, dirs = [], []
    # Share the cores: oversubscribed torch threads spin-wait (two 2-thread runs on 2
    # cores went from 2.5 to 27 s per round).
    threads = max(1, min(2, (os.cpu_count() or 1) // parallel)) if parallel > 1 else 0
    for seed in seeds:
        for recipe in recipes:
            name = run_name(recipe, preset, seed)
            dirs.append(os.path.join(runs_dir, name))
            if os.path.isfile(os.path.join(runs_dir, name, "results.json")):
                continue
            jobs.append((name, job_command(recipe, seed, preset, runs_dir, extra, threads)))
    run_jobs(jobs, runs_dir, parallel)
    return [d for d in dirs if os.path.isfile(os.path.join(d, "results.json"))]


def run_jobs(jobs: list[tuple[str, list[str]]], runs_dir: str, parallel: int = 1) -> None:
    """Run (name, command) training jobs, ``parallel`` at a time, each logging to
    ``runs_dir/<name>.log``, with a bar over the jobs."""
    jobs = list(jobs)
    if not jobs:  # every run already finished: no empty 0/0 bar on the console
        return
    os.makedirs(runs_dir, exist_ok=True)
    running: list[tuple[str, subprocess.Popen, float]] = []
    bar = tqdm(total=len(jobs), desc="comparison runs", unit="run", dynamic_ncols=True)
    while jobs or running:
        while jobs and len(running) < parallel:
            name, cmd = jobs.pop(0)
            log = open(os.path.join(runs_dir, f"{name}.log"), "a")  # a resumed run keeps its first log
            running.append((name, subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT),
                            time.time()))
            bar.write(f"started {name}" + (" (resumed)" if "--resume" in cmd else ""))
        time.sleep(2)
        for item in list(running):
            name, proc, start = item
            if proc.poll() is not None:
                running.remove(item)
                status = "done" if proc.returncode == 0 else f"FAILED (exit {proc.returncode})"
                bar.write(f"{status} {name} in {(time.time() - start) / 60:.1f} min")
                bar.update(1)
    bar.close()


def compare(run_dirs: list[str], out: str, *, inference_calls: int = 300,
            allow_mixed: tuple[str, ...] = ()) -> dict:
    """Aggregate the runs, draw every figure, write the summaries; ``BadInput`` before any
    write when the runs mix settings outside their methods (``allow_mixed`` overrules fields)."""
    from pipeline.evaluation.claims import claims_markdown, judge_claims
    from pipeline.evaluation.costs import comparison_costs, costs_markdown
    from pipeline.evaluation.fairness import check_one_setting
    from pipeline.evaluation.inference import inference_table
    from pipeline.evaluation.reliable import reliable_markdown, reliable_stats

    runs = [load_run(d) for d in run_dirs]
    mixed = check_one_setting(runs, tuple(allow_mixed))
    result = aggregate(runs)
    result["mixed_settings"] = mixed
    splits, cases, validation = _splits_and_cases(runs)
    result.update({"splits": splits, "cases": cases, "run_dirs": [project_relative(d) for d in run_dirs]})
    if validation is not None:
        result[VALIDATION] = validation
    result["inference"] = inference_table(runs, calls=inference_calls)
    result["reliable"] = reliable_stats(result)
    result["claims"] = [c for split in splits for c in judge_claims(result, split)]
    order = method_order(result["summary"])
    result["costs"] = comparison_costs(runs, order)
    os.makedirs(out, exist_ok=True)
    for draw in FIGURES.values():
        draw(Comparison(runs, result), out)
    with open(os.path.join(out, "inference.md"), "w") as f:
        f.write(inference_markdown(result["inference"]))
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write(summary_markdown(result))
    with open(os.path.join(out, "reliable.md"), "w") as f:
        f.write(reliable_markdown(result["reliable"], order))
    with open(os.path.join(out, "claims.md"), "w") as f:
        f.write(claims_markdown(result["claims"]))
    with open(os.path.join(out, "costs.md"), "w") as f:
        f.write(costs_markdown(result["costs"]))
    tmp = os.path.join(out, "comparison.json.tmp")
    with open(tmp, "w") as f:
        json.dump(result, f, indent=2)
    os.replace(tmp, os.path.join(out, "comparison.json"))
    return result


def inference_markdown(table: dict) -> str:
    lines = ["| method | median (ms) | 25th-75th percentile (ms) | what one step runs |", "|---|---|---|---|"]
    for method in method_order(table):  # registry order, as every table
        r = table[method]
        if r["median_ms"] is None:
            lines.append(f"| {method} | - | - | {r['step']} |")
            continue
        spread = f"{r['p25_ms']:.3f}-{r['p75_ms']:.3f}"
        lines.append(f"| {method} | {r['median_ms']:.3f} | {spread} | {r['step']} |")
    return "\n".join(lines) + "\n"


def format_summary(result: dict) -> str:
    lines = []
    for method, splits in result["summary"].items():
        seeds = len(result["runs"][method])
        for split, v in splits.items():
            lines.append(f"{method:16} {split:5} MELV {v['MELV_mean_of_medians']:.3f} "
                         f"MERP {v['MERP_mean_of_medians']:.3f} ({v['cells']} cells, {seeds} runs)")
    for method, gaps in result["missing"].items():
        lines.append(f"MISSING for {method}: {', '.join(gaps)}")
    return "\n".join(lines)
