"""When does knowing the fault help? The oracle, the memoryless policy and the adaptive methods,
on the forward experiment and on the hidden-fault one (issue 58's item 5).

    python results/identification/study.py train --experiment forward|hidden [--seeds 0 1 2]
    python results/identification/study.py report --experiment forward|hidden

``train`` runs each method at each seed, seed-major, one run at a time, at the quick preset and
the recipes' defaults (one commit, collector, optimizer and budget), into
``<experiment>/runs``: Ref+Oracle (the bound), Ref+PartSAC (the memoryless policy: the same
SAC on the same tasks, z = 0), then the methods that adapt. Ref+RMA's student distils the same
seed's oracle (``--teacher``), so its seed runs after that oracle. A finished run is skipped, a
killed one resumes from its last checkpoint, and a file ``STOP`` in the runs folder stops the
study before its next run.

``report`` compares the finished runs (``pipeline.compare``, which refuses mixed settings) into
``<experiment>/compare`` and writes ``<experiment>/gain.json`` and ``gain.md``, per split:
the oracle's gain over the memoryless policy (IQM difference, 95 % interval), the oracle's with
the reference leg held at FL (the latent's share of that gain), and each adaptive method's share
of the oracle's gain (``pipeline.evaluation.reliable.gain_recovered``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)

from pipeline.evaluation.compare import job_command, run_jobs  # noqa: E402

ORACLE, MEMORYLESS = "Ref+Oracle", "Ref+PartSAC"
METHODS = {
    "forward": ("oracle", "part_sac", "rma"),
    "hidden": ("oracle", "part_sac", "rma", "meta_sac", "redq_train_tasks", "meta_redq", "ref_only"),
}
"""Per experiment, the recipes in the order each seed runs them (the oracle before its student)."""
ADAPTIVE = ("Ref+RMA", "Ref+MetaRL", "Ref+MetaREDQ", "REDQ-train")
"""The methods whose share of the oracle's gain is reported, where they ran."""
PRESET = "quick"


def run_dir(experiment: str, recipe: str, seed: int, preset: str = PRESET) -> str:
    return os.path.join(HERE, experiment, "runs", f"{recipe}__{preset}__seed{seed}")


def flags(experiment: str, recipe: str, seed: int, preset: str) -> list[str]:
    out = ["--experiment", experiment]
    if recipe == "rma":
        teacher = run_dir(experiment, "oracle", seed, preset)
        out += ["--teacher", os.path.join(teacher, "checkpoints", "last.pt")]
    return out


def train(experiment: str, seeds, preset: str = PRESET) -> None:
    runs = os.path.join(HERE, experiment, "runs")
    for seed in seeds:
        for recipe in METHODS[experiment]:
            if os.path.exists(os.path.join(runs, "STOP")):
                print(f"STOP found in {runs}: no further runs", flush=True)
                return
            if recipe == "ref_only" and seed > min(seeds):
                continue  # deterministic: one run
            name = os.path.basename(run_dir(experiment, recipe, seed, preset))
            if os.path.isfile(os.path.join(runs, name, "results.json")):
                continue
            cmd = job_command(recipe, seed, preset, runs, flags(experiment, recipe, seed, preset), name=name)
            run_jobs([(name, cmd)], runs)


def held_at_fl_scores(done: list[str], split: str) -> dict:
    """The oracle's [runs, cells] MELV on ``split`` with the reference leg held at FL, from its
    runs' ``reference_held_at_FL`` records (the comparison reads only the main records)."""
    import numpy as np

    rows = []
    for d in done:
        with open(os.path.join(d, "results.json")) as f:
            res = json.load(f)
        held = res.get("reference_held_at_FL")
        if not held:
            continue
        cells = {(r["task"], r["case"]): r["MELV"] for r in held["records"]
                 if r["split"] == split and r["method"].endswith("[FL]")}
        rows.append([cells[c] for c in sorted(cells)])
    return {f"{ORACLE} [FL]": np.asarray(rows)} if rows else {}


def report(experiment: str, preset: str = PRESET) -> dict:
    from pipeline.evaluation.compare import compare
    from pipeline.evaluation.evaluate import evaluated_splits
    from pipeline.evaluation.reliable import gain, gain_recovered, score_matrices

    runs = os.path.join(HERE, experiment, "runs")
    done = sorted(os.path.join(runs, d) for d in os.listdir(runs)
                  if os.path.isfile(os.path.join(runs, d, "results.json")))
    result = compare(done, os.path.join(HERE, experiment, "compare"), inference_calls=50)
    out = {"experiment": experiment, "runs": [os.path.basename(d) for d in done], "splits": {}}
    oracle_runs = [d for d in done if os.path.basename(d).startswith("oracle__")]
    for split in evaluated_splits(result):
        scores = score_matrices(result, split)
        if ORACLE not in scores or MEMORYLESS not in scores:
            continue
        entry = {"oracle_gain": gain(scores, ORACLE, MEMORYLESS)}
        held = held_at_fl_scores(oracle_runs, split)
        if held and held[f"{ORACLE} [FL]"].shape[1] == scores[ORACLE].shape[1]:
            entry["oracle_held_at_FL_gain"] = gain({**scores, **held}, f"{ORACLE} [FL]", MEMORYLESS)
        entry["recovered"] = [gain_recovered(scores, m, MEMORYLESS, ORACLE) for m in ADAPTIVE if m in scores]
        out["splits"][split] = entry
    with open(os.path.join(HERE, experiment, "gain.json"), "w") as f:
        json.dump(out, f, indent=2)
    with open(os.path.join(HERE, experiment, "gain.md"), "w") as f:
        f.write(gain_markdown(out))
    print(gain_markdown(out))
    return out


def _interval(values) -> str:
    point, low, high = values
    if point is None:
        return "-"
    tail = "" if low is None else f" [{low:.3f}, {high:.3f}]"
    return f"{point:.3f}{tail}"


def gain_markdown(out: dict) -> str:
    lines = [f"Experiment `{out['experiment']}`, {len(out['runs'])} runs. MELV IQM differences and shares "
             "[95 % CI] (rliable; settled: the interval's low end above 0)", "",
             "| split | oracle - memoryless | settled | oracle held at FL - memoryless | "
             + " | ".join(f"{m}: share of the oracle's gain" for m in ADAPTIVE) + " |",
             "|---|---|---|---|" + "---|" * len(ADAPTIVE)]
    for split, e in out["splits"].items():
        held = e.get("oracle_held_at_FL_gain")
        shares = {r["method"]: _interval(r["recovered"]) for r in e["recovered"]}
        lines.append(f"| {split} | {_interval(e['oracle_gain']['gain'])} | "
                     f"{'yes' if e['oracle_gain']['settled_above_zero'] else 'no'} | "
                     f"{_interval(held['gain']) if held else '-'} | "
                     + " | ".join(shares.get(m, "-") for m in ADAPTIVE) + " |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=["train", "report"])
    parser.add_argument("--experiment", choices=list(METHODS), required=True)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--preset", default=PRESET)
    args = parser.parse_args()
    if args.what == "train":
        train(args.experiment, args.seeds, args.preset)
    else:
        report(args.experiment, args.preset)


if __name__ == "__main__":
    main()
