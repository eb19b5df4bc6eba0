"""Evaluation of a policy against Ref-Only on every train and test task at Fig. 3's two cases:
MELV and MERP over evaluation seeds, the recognizer's accuracy and confusion matrix, the
table printed and the files written (``results.json``, ``fig3_bars.png``,
``recognizer_confusion.png`` where the method has a recognizer). Ref-Only is deterministic,
so it runs once per case."""

from __future__ import annotations

import json
import os

import numpy as np
from tqdm import tqdm

from pipeline.evaluation.episodes import run_episodes
from pipeline.evaluation.plots import plot_confusion, plot_fig3
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.tasks import VALIDATION
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import CASES, case_fault, task_leg
from pipeline.world.robots import LEGS

BASELINE = "Ref-Only"


def evaluate(agent, robot, *, splits: dict[str, tuple[str, ...]], env_config: EnvConfig,
             seeds=(0, 1, 2), adapt_steps: int = 50, cases=tuple(CASES), method: str = "Ref+MetaRL",
             use_context: bool = True, residual: str = "joint",
             residual_bound: float = DEFAULT_RESIDUAL_BOUND, controller=None,
             validation: dict | None = None, split_cases: dict | None = None) -> dict:
    """Ref-Only and the learned ``method`` on every task of ``splits`` at each case, and on the
    ``validation`` split (``pipeline.learn.tasks.validation_split``: its tasks at its own cases;
    records of split ``validation``, in the same episode sets) when given. Every split runs at
    ``cases`` (Fig. 3's), or at its own where ``split_cases`` (``{split: {case: values}}``, an
    experiment's, ``pipeline.learn.tasks.split_cases``) gives them.

    The learned policy runs with Algorithm 2 when ``use_context``, else with z = 0 and
    reference leg FL (the SAC baselines); ``residual`` names the action's meaning.
    ``controller(true_legs)``, when given, makes the method's ``run_episodes`` controller
    instead (a policy that is not an ``Agent``, e.g. the Decision Transformer). With
    ``agent=None`` and no ``controller`` only Ref-Only runs (the ref_only recipe).
    """
    if agent is None and controller is None:
        seeds = ()
    if not seeds:  # Ref-Only alone
        method = BASELINE
    per_split = ({split: dict(split_cases[split]) for split in splits} if split_cases is not None else
                 {split: {c: CASES[c] for c in cases} for split in splits})
    jobs = [(split, task, case)
            for split, tasks in splits.items() for task in tasks for case in per_split[split]]
    case_angles = {c: v for table in per_split.values() for c, v in table.items()}
    evaluated_cases = dict(case_angles)
    if validation is not None:
        jobs += [(VALIDATION, task, case) for task in validation["tasks"] for case in validation["cases"]]
        case_angles.update(validation["cases"])
    faults = [case_fault(task, case, case_angles) for _, task, case in jobs]
    true_legs = [task_leg(task) for _, task, _ in jobs]
    runs: dict[tuple, dict[str, list]] = {}
    # One batched episode set per seed (and one of Ref-Only): the bar counts their control steps.
    bar = tqdm(total=(1 + len(seeds)) * env_config.max_steps, unit="step", dynamic_ncols=True,
               desc=f"evaluate {len(jobs)} cells x {1 + len(seeds)} episode sets")
    ref = run_episodes(robot, faults, env_config, seed=0, progress=bar)
    for job, (_, m) in zip(jobs, ref):
        runs[(*job, BASELINE)] = {"MELV": [m["MELV"]], "MERP": [m["MERP"]], "fell": [m["fell"]]}
    confusion = np.zeros((len(LEGS), len(LEGS)), dtype=int)
    per_split_hits: dict[str, list[bool]] = {s: [] for s in dict.fromkeys(job[0] for job in jobs)}
    for seed in seeds:
        policy = (controller(true_legs) if controller is not None else
                  Adaptive(agent, adapt_steps=adapt_steps, true_legs=true_legs, use_context=use_context))
        out = run_episodes(robot, faults, env_config, seed=seed, controller=policy, residual=residual,
                           residual_bound=residual_bound, progress=bar)
        for job, (_, m) in zip(jobs, out):
            rec = runs.setdefault((*job, method), {"MELV": [], "MERP": [], "fell": []})
            rec["MELV"].append(m["MELV"])
            rec["MERP"].append(m["MERP"])
            rec["fell"].append(m["fell"])
            adaptation = m.get("adaptation", {})
            # Algorithm 2's reading, or the online module's last decision (None: it never decided)
            pred = adaptation.get("predicted_leg", adaptation.get("decided_leg"))
            true = adaptation.get("true_leg")
            if pred is not None:
                confusion[LEGS.index(true), LEGS.index(pred)] += 1
                per_split_hits[job[0]].append(pred == true)
    bar.close()
    records = []
    for (split, joint, case, label), rec in runs.items():
        records.append({
            "task": joint, "split": split, "case": case, "method": label, "seeds": len(rec["MELV"]),
            "MELV": float(np.mean(rec["MELV"])), "MELV_std": float(np.std(rec["MELV"])),
            "MERP": float(np.mean(rec["MERP"])), "MERP_std": float(np.std(rec["MERP"])),
            "MELV_all": rec["MELV"], "MERP_all": rec["MERP"], "falls": int(np.sum(rec["fell"])),
        })
    summary = {}
    for split in per_split_hits:  # the splits, validation last
        for name in dict.fromkeys((BASELINE, method)):
            sel = [r for r in records if r["split"] == split and r["method"] == name]
            summary[f"{split}/{name}"] = {"MELV": float(np.mean([r["MELV"] for r in sel])),
                                            "MERP": float(np.mean([r["MERP"] for r in sel]))}
    hits = [h for v in per_split_hits.values() for h in v]
    recognizer = {
        "legs": list(LEGS), "confusion": confusion.tolist(),
        "note": "rows: true injured leg, columns: predicted leg; one adaptation per episode",
        "accuracy": float(np.mean(hits)) if hits else None,
        "accuracy_by_split": {s: (float(np.mean(v)) if v else None) for s, v in per_split_hits.items()},
    }
    out = {"method": method, "records": records, "summary": summary, "recognizer": recognizer,
           "seeds": list(seeds), "adapt_steps": adapt_steps,
           "cases": evaluated_cases, "splits": {k: list(v) for k, v in splits.items()}}
    if split_cases is not None:
        out["split_cases"] = {split: list(table) for split, table in per_split.items()}
    if validation is not None:  # apart from "splits"/"cases", which stay Fig. 3's (its figures read them)
        out[VALIDATION] = {"tasks": list(validation["tasks"]), "cases": dict(validation["cases"])}
    return out


def evaluated_splits(results: dict) -> list[str]:
    """The splits a run or a comparison reports: Fig. 3's (``splits``), then validation if it has one."""
    return [*results["splits"], *([VALIDATION] if VALIDATION in results else [])]


def fig3_records(results: dict) -> list[dict]:
    """The records of Fig. 3's splits (what its figures and the console's cell table show): the
    validation split's are the training joints at other angles."""
    return [r for r in results["records"] if r["split"] in results["splits"]]


def split_cells(results: dict, split: str) -> list[tuple[str, str]]:
    """A split's (task, case) cells in a fixed order: its tasks at Fig. 3's cases, the validation
    split's tasks at its own cases."""
    if split == VALIDATION:
        return [(t, c) for t in results[VALIDATION]["tasks"] for c in results[VALIDATION]["cases"]]
    return [(t, c) for t in results["splits"][split] for c in results["cases"]]


def relative_gain(results: dict, split: str = "test") -> dict[str, float]:
    s = results["summary"]
    ref, meta = s[f"{split}/{BASELINE}"], s[f"{split}/{results.get('method', 'Ref+MetaRL')}"]
    return {"MELV_relative": (meta["MELV"] - ref["MELV"]) / max(abs(ref["MELV"]), 1e-9),
            "MERP_difference": meta["MERP"] - ref["MERP"]}


def eval_metrics(results: dict) -> dict[str, float]:
    """A run's fixed ``eval/*`` metric names: MELV and MERP per split and method, and on
    forward runs the method's relative gain over Ref-Only on the test tasks."""
    out = {f"eval/{k}/{m}": v[m] for k, v in results["summary"].items() for m in ("MELV", "MERP")}
    if f"test/{BASELINE}" in results["summary"]:
        out.update({f"eval/test/{k}": v for k, v in relative_gain(results).items()})
    return out


MAX_CELL_ROWS = 12
"""Tasks up to which the console table shows every cell; above it (Figs. 11-12's pair tasks) only
the split means, with a pointer to ``results.json``."""


def format_table(results: dict, run_dir: str | None = None) -> str:
    """The console's short table: MELV per task and case for each method (one row per task), the
    split means of MELV and MERP, the gain over Ref-Only, the recognizer, and where the run is."""
    methods = list(dict.fromkeys([BASELINE, results.get("method", BASELINE)]))
    shown = fig3_records(results)  # the validation split shows its means below, not its cells
    cases = list(dict.fromkeys(r["case"] for r in shown))
    cell = {(r["split"], r["task"], r["case"], r["method"]): r["MELV"] for r in shown}
    tasks = list(dict.fromkeys((r["split"], r["task"]) for r in shown))
    seeds = max((r["seeds"] for r in results["records"] if r["method"] != BASELINE), default=1)
    lines = []
    if len(tasks) <= MAX_CELL_ROWS:
        width = 6 * len(cases) + 1
        lines.append(f"MELV by task, cases {' / '.join(cases)} (mean over {seeds} evaluation seed(s))")
        lines.append(f"{'split':6} {'task':9}" + "".join(f"{m:>{max(width, len(m) + 2)}}" for m in methods))
        for split, task in tasks:
            row = f"{split:6} {task:9}"
            for m in methods:
                values = " ".join(f"{cell[(split, task, c, m)]:5.3f}" if (split, task, c, m) in cell
                                  else "  -  " for c in cases)
                row += f"{values:>{max(width, len(m) + 2)}}"
            lines.append(row)
    lines.append(f"{'mean':6} {'split/method':24} {'MELV':>6} {'MERP':>6}")
    for key, v in results["summary"].items():
        lines.append(f"{'':6} {key:24} {v['MELV']:6.3f} {v['MERP']:6.3f}")
    if "test" in results["splits"] and results.get("method") != BASELINE:
        gain = relative_gain(results)
        lines.append(f"test: {results.get('method', 'Ref+MetaRL')} vs Ref-Only MELV "
                     f"{100 * gain['MELV_relative']:+.1f}% "
                     f"(target >= +20%), MERP {gain['MERP_difference']:+.3f} (target >= 0)")
    acc = results["recognizer"]["accuracy"]
    if acc is not None:
        by_split = ", ".join(f"{k} {v:.2f}" for k, v in results["recognizer"]["accuracy_by_split"].items()
                             if v is not None)
        lines.append(f"recognizer: injured leg named in {acc:.0%} of adaptations ({by_split})")
    if "diagnostics" in results:
        from pipeline.evaluation.diagnostics import format_diagnostics

        lines.append(format_diagnostics(results["diagnostics"]))
    if run_dir is not None:
        lines.append(f"run folder: {run_dir} (every cell with its spread: results.json)")
    return "\n".join(lines)


def write_results(results: dict, out_dir: str, title: str) -> None:
    os.makedirs(out_dir, exist_ok=True)
    tmp = os.path.join(out_dir, "results.json.tmp")
    with open(tmp, "w") as f:
        json.dump(results, f, indent=2)
    os.replace(tmp, os.path.join(out_dir, "results.json"))
    plot_fig3(results, os.path.join(out_dir, "fig3_bars.png"), title)
    if results["recognizer"]["accuracy"] is not None:  # a method without a recognizer: no empty matrix
        plot_confusion(results["recognizer"], os.path.join(out_dir, "recognizer_confusion.png"))
