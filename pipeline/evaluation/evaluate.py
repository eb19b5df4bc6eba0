"""Evaluation of a policy against Ref-Only on every train and test task at Fig. 3's two cases:
MELV and MERP over evaluation seeds, the recognizer's accuracy and confusion matrix, the
table printed and the files written (``results.json``, ``fig3_bars.png``,
``recognizer_confusion.png`` where the method has a recognizer). Ref-Only is deterministic,
so it runs once per case."""

from __future__ import annotations

import json
import os

import numpy as np

from pipeline.evaluation.episodes import run_episodes
from pipeline.evaluation.plots import plot_confusion, plot_fig3
from pipeline.learn.adaptation import Adaptive
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import CASES, case_fault, task_joints, task_leg
from pipeline.world.robots import LEGS

BASELINE = "Ref-Only"


def evaluate(agent, robot, *, splits: dict[str, tuple[str, ...]], env_config: EnvConfig,
             seeds=(0, 1, 2), adapt_steps: int = 50, cases=tuple(CASES), method: str = "Ref+MetaRL",
             use_context: bool = True, residual: str = "joint",
             residual_bound: float = DEFAULT_RESIDUAL_BOUND, controller=None) -> dict:
    """Ref-Only and the learned ``method`` on every task of ``splits`` at each case.

    The learned policy runs with Algorithm 2 when ``use_context``, else with z = 0 and
    reference leg FL (the SAC baselines); ``residual`` names the action's meaning.
    ``controller(true_legs)``, when given, makes the method's ``run_episodes`` controller
    instead (a policy that is not an ``Agent``, e.g. the Decision Transformer). With
    ``agent=None`` and no ``controller`` only Ref-Only runs (the ref_only recipe).
    """
    if agent is None and controller is None:
        method, seeds = BASELINE, ()
    jobs = [(split, joint, case) for split, joints in splits.items() for joint in joints for case in cases]
    faults = [case_fault(task_joints(task), case) for _, task, case in jobs]
    true_legs = [task_leg(task) for _, task, _ in jobs]
    runs: dict[tuple, dict[str, list]] = {}
    ref = run_episodes(robot, faults, env_config, seed=0)
    for job, (_, m) in zip(jobs, ref):
        runs[(*job, BASELINE)] = {"MELV": [m["MELV"]], "MERP": [m["MERP"]], "fell": [m["fell"]]}
    confusion = np.zeros((len(LEGS), len(LEGS)), dtype=int)
    per_split_hits: dict[str, list[bool]] = {s: [] for s in splits}
    for seed in seeds:
        policy = (controller(true_legs) if controller is not None else
                  Adaptive(agent, adapt_steps=adapt_steps, true_legs=true_legs, use_context=use_context))
        out = run_episodes(robot, faults, env_config, seed=seed, controller=policy, residual=residual,
                           residual_bound=residual_bound)
        for job, (_, m) in zip(jobs, out):
            rec = runs.setdefault((*job, method), {"MELV": [], "MERP": [], "fell": []})
            rec["MELV"].append(m["MELV"])
            rec["MERP"].append(m["MERP"])
            rec["fell"].append(m["fell"])
            adaptation = m.get("adaptation", {})
            pred, true = adaptation.get("predicted_leg"), adaptation.get("true_leg")
            if pred is not None:
                confusion[LEGS.index(true), LEGS.index(pred)] += 1
                per_split_hits[job[0]].append(pred == true)
    records = []
    for (split, joint, case, method), rec in runs.items():
        records.append({
            "task": joint, "split": split, "case": case, "method": method, "seeds": len(rec["MELV"]),
            "MELV": float(np.mean(rec["MELV"])), "MELV_std": float(np.std(rec["MELV"])),
            "MERP": float(np.mean(rec["MERP"])), "MERP_std": float(np.std(rec["MERP"])),
            "MELV_all": rec["MELV"], "MERP_all": rec["MERP"], "falls": int(np.sum(rec["fell"])),
        })
    summary = {}
    for split in splits:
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
    return {"method": method, "records": records, "summary": summary, "recognizer": recognizer,
            "seeds": list(seeds), "adapt_steps": adapt_steps,
            "cases": {c: CASES[c] for c in cases}, "splits": {k: list(v) for k, v in splits.items()}}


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


def format_table(results: dict) -> str:
    lines = [f"{'split':6} {'task':8} {'case':4} {'method':16} {'MELV':>13} {'MERP':>13}"]
    for r in sorted(results["records"], key=lambda r: (r["split"] != "train", r["task"], r["case"],
                                                       r["method"])):
        lines.append(f"{r['split']:6} {r['task']:8} {r['case']:4} {r['method']:16} "
                     f"{r['MELV']:6.3f}+-{r['MELV_std']:.3f} {r['MERP']:6.3f}+-{r['MERP_std']:.3f}")
    for key, v in results["summary"].items():
        lines.append(f"mean {key:22} MELV {v['MELV']:.3f} MERP {v['MERP']:.3f}")
    if "test" in results["splits"] and results.get("method") != BASELINE:
        gain = relative_gain(results)
        lines.append(f"test: {results.get('method', 'Ref+MetaRL')} vs Ref-Only MELV "
                     f"{100 * gain['MELV_relative']:+.1f}% "
                     f"(target >= +20%), MERP {gain['MERP_difference']:+.3f} (target >= 0)")
    acc = results["recognizer"]["accuracy"]
    lines.append(f"recognizer accuracy {acc if acc is None else round(acc, 3)} "
                 f"by split {results['recognizer']['accuracy_by_split']}")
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
