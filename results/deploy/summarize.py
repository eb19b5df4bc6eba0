"""Summarize ``run.sh``'s deploy episodes against the eager-torch evaluation of the same checkpoint.

    python results/deploy/summarize.py --results runs/<run>/results.json --deploy-dir runs/deploy-eval \
        [--variants filter nofilter hold] [--out results/deploy/deploy_vs_torch.json]

Reads ``<deploy-dir>/<variant>-<task>=<angle>-<seed>/metrics.json`` as ``run.sh`` writes them.
Cells are Fig. 3's 16 (8 stuck joints x 2 cases); a cell's value is the mean over deploy seeds,
a split's the mean over its cells, as in the run's own ``results.json``.
"""

import glob
import json
import os
import sys

import numpy as np

from pipeline.cli import ArgumentParser, CliError, fail


def torch_cells(results: dict, method: str) -> dict:
    """(task, case) -> the run's evaluation record of ``method``."""
    return {(r["task"], r["case"]): r for r in results["records"] if r["method"] == method}


def deploy_cells(deploy_dir: str, variant: str, cases: dict) -> dict:
    """(task, case) -> list of metrics.json of that variant's episodes, ordered by seed."""
    angle_to_case = {}
    for case, angles in cases.items():
        for joint in ("hip", "knee"):
            angle_to_case[(joint, float(angles[joint]))] = case
    cells: dict = {}
    for path in sorted(glob.glob(os.path.join(deploy_dir, f"{variant}-*", "metrics.json"))):
        with open(path) as f:
            m = json.load(f)
        (task, angle), = m["stuck"].items()
        case = angle_to_case[(task.split("_")[1], float(angle))]
        cells.setdefault((task, case), []).append(m)
    for episodes in cells.values():
        episodes.sort(key=lambda m: m["seed"])
    return cells


def summarize(results: dict, deploy_dir: str, variants: list[str], method: str) -> dict:
    split_of = {t: s for s, tasks in results["splits"].items() for t in tasks}
    reference = torch_cells(results, method)
    rows = []
    for (task, case), rec in sorted(reference.items()):
        rows.append({"task": task, "case": case, "split": split_of[task],
                     "torch": {"MELV": rec["MELV_all"], "MERP": rec["MERP_all"]}})
    for variant in variants:
        cells = deploy_cells(deploy_dir, variant, results["cases"])
        missing = [f"{r['task']}/{r['case']}" for r in rows if (r["task"], r["case"]) not in cells]
        if missing:
            raise CliError(f"{variant} has no deploy episodes for {', '.join(missing)} "
                           f"in {deploy_dir}; valid: a folder run.sh wrote with that variant")
        for row in rows:
            episodes = cells[(row["task"], row["case"])]
            row[variant] = {
                "MELV": [m["MELV"] for m in episodes],
                "MERP": [m["MERP"] for m in episodes],
                "falls": sum(bool(m["fell"]) for m in episodes),
                "predicted_legs": [m.get("adaptation", {}).get("predicted_leg") for m in episodes],
            }

    def split_mean(key, metric, split=None):
        return float(np.mean([np.mean(r[key][metric]) for r in rows if split in (None, r["split"])]))

    out = {"summary": {}, "mean_abs_cell_gap": {}, "max_abs_cell_gap_MELV": {}, "falls": {},
           "recognizer_hits_train": {}}
    train = [r for r in rows if r["split"] == "train"]
    for key in ["torch", *variants]:
        out["summary"][key] = {s: {m: split_mean(key, m, None if s == "all" else s) for m in ("MELV", "MERP")}
                               for s in ("train", "test", "all")}
    for variant in variants:
        gaps = {m: [abs(np.mean(r[variant][m]) - np.mean(r["torch"][m])) for r in rows]
                for m in ("MELV", "MERP")}
        out["mean_abs_cell_gap"][variant] = {m: float(np.mean(g)) for m, g in gaps.items()}
        out["max_abs_cell_gap_MELV"][variant] = float(np.max(gaps["MELV"]))
        out["falls"][variant] = sum(r[variant]["falls"] for r in rows)
        out["recognizer_hits_train"][variant] = sum(
            leg == r["task"].split("_")[0] for r in train for leg in r[variant]["predicted_legs"])
    out["rows"] = rows
    return out


def main(argv=None) -> int:
    p = ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--results", required=True, help="the run's results.json (eager-torch evaluation)")
    p.add_argument("--deploy-dir", default="runs/deploy-eval", help="where run.sh wrote the episodes")
    p.add_argument("--variants", nargs="+", default=["filter", "nofilter", "hold"])
    p.add_argument("--method", default="Ref+MetaRL", help="the method's name in results.json")
    p.add_argument("--out", help="write the summary here (JSON); prints the headline either way")
    a = p.parse_args(argv)
    if not os.path.isfile(a.results):
        return fail(CliError(f"no results file {a.results}; valid: a run's results.json"))
    with open(a.results) as f:
        results = json.load(f)
    try:
        out = {"results": a.results, "deploy_dir": a.deploy_dir, "variants": a.variants,
               **summarize(results, a.deploy_dir, a.variants, a.method)}
    except CliError as err:
        return fail(err)
    for key, splits in out["summary"].items():
        cols = [f"{s} MELV {v['MELV']:.3f} MERP {v['MERP']:.3f}" for s, v in splits.items()]
        print(f"{key:9s} " + "  ".join(cols))
    if a.out:
        with open(a.out + ".tmp", "w") as f:
            json.dump(out, f, indent=1)
        os.replace(a.out + ".tmp", a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
