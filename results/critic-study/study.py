"""The critic study: (value net V or none) x (2 or 10 Q nets), with the encoder and without it.

    python results/critic-study/study.py train [--seeds 0 1 2] [--runs-dir DIR]
    python results/critic-study/study.py report [--runs-dir DIR]
    python results/critic-study/study.py table [--runs-dir DIR]

``train`` runs every cell at each seed, seed-major (every cell's seed 0 before any seed 1, so a
study cut short still covers every cell), one run at a time, at the quick preset and the
recipes' defaults but for the critic form. A finished run is skipped and a killed one resumes
from its last checkpoint (``pipeline.compare``'s job runner). A file ``STOP`` in the runs folder
stops the study before it starts another run (the one running finishes).

``table`` prints the README's table of finished runs (train / validation / test MELV and the
training loop's wall time, from each run's ``results.json``).

``report`` compares the finished runs (``pipeline.compare``: one commit, collector, optimizer
and budget, refused otherwise) into ``compare/``, then writes ``factors.md`` and ``factors.json``
(each factor's probability of improvement per level of the other, with and without the
encoder, on every split; wall time per run and per gradient step) and ``cells.png``.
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

ENSEMBLE = ["--num-critics", "10", "--critic-subset", "2"]
FORMS = {"twin_v": [], "twin": [], "ensemble_v": ENSEMBLE, "ensemble": ENSEMBLE}
"""The critic forms of the 2 x 2 and their flags (pipeline/learn/critic_forms.py)."""
ENCODERS = {"meta_sac": "Ref+MetaRL", "part_sac": "Ref+PartSAC"}
"""With the encoder (meta-SAC) and without it (SAC on the same four tasks, z = 0)."""
PRESET = "quick"
"""The study's preset (``--preset smoke`` checks the plumbing in a minute)."""


def label(recipe: str, form: str) -> str:
    return f"{ENCODERS[recipe]} [{form}]"


def cells() -> list[tuple[str, str, str, list[str]]]:
    """(run-name stem, recipe, label, flags) of the eight cells."""
    return [(f"{recipe}_{form}", recipe, label(recipe, form), ["--critic", form, *flags,
             "--method", label(recipe, form)])
            for recipe in ENCODERS for form, flags in FORMS.items()]


def run_dirs(runs_dir: str, seeds, preset: str = PRESET) -> list[str]:
    return [os.path.join(runs_dir, f"{stem}__{preset}__seed{seed}") for seed in seeds for stem, *_ in cells()]


def train(runs_dir: str, seeds, preset: str = PRESET) -> None:
    for seed in seeds:
        for stem, recipe, _, flags in cells():
            if os.path.exists(os.path.join(runs_dir, "STOP")):
                print(f"STOP found in {runs_dir}: no further runs", flush=True)
                return
            name = f"{stem}__{preset}__seed{seed}"
            if os.path.isfile(os.path.join(runs_dir, name, "results.json")):
                continue
            cmd = job_command(recipe, seed, preset, runs_dir, flags, name=name)
            run_jobs([(name, cmd)], runs_dir)


FACTORS = {
    "V (twin_v over twin: 2 Q nets)": ("twin_v", "twin"),
    "V (ensemble_v over ensemble: 10 Q nets)": ("ensemble_v", "ensemble"),
    "10 Q nets (ensemble_v over twin_v: with V)": ("ensemble_v", "twin_v"),
    "10 Q nets (ensemble over twin: no V)": ("ensemble", "twin"),
}
"""Each factor at each level of the other: P(X > Y) of the two forms' runs."""


def factor_pairs() -> list[tuple[str, str, str]]:
    pairs = [(label(r, x), label(r, y), f"{factor}, {ENCODERS[r]}")
             for factor, (x, y) in FACTORS.items() for r in ENCODERS]
    pairs += [(label("meta_sac", f), label("part_sac", f), f"the encoder, {f}") for f in FORMS]
    return pairs


def report(runs_dir: str, preset: str = PRESET, out_dir: str = HERE) -> None:
    from pipeline.evaluation.compare import compare
    from pipeline.evaluation.costs import run_costs
    from pipeline.evaluation.evaluate import evaluated_splits
    from pipeline.evaluation.reliable import improvement, interval_estimates, score_matrices

    done = [d for d in run_dirs(runs_dir, range(100), preset)
            if os.path.isfile(os.path.join(d, "results.json"))]
    result = compare(done, os.path.join(out_dir, "compare"), inference_calls=50)
    out = {"runs": len(done), "splits": {}, "wall": {}}
    order = [s for s in ("train", "validation", "test") if s in evaluated_splits(result)]
    for split in order:
        scores = score_matrices(result, split)
        out["splits"][split] = {"iqm": interval_estimates(scores),
                                "pairs": improvement(scores, factor_pairs())}
    for d in done:
        with open(os.path.join(d, "results.json")) as f:
            res = json.load(f)
        wall = res.get("wall_s", {})
        row = out["wall"].setdefault(res["method"], {"loop_s": [], "step_ms": []})
        row["loop_s"].append(run_costs(wall)["loop"])
        if res.get("updates"):
            row["step_ms"].append(1e3 * wall.get("update", 0.0) / res["updates"])
    if "validation" in out["splits"]:
        out["decision"] = decide(score_matrices(result, "validation"), out["splits"]["validation"]["iqm"])
    with open(os.path.join(out_dir, "factors.json"), "w") as f:
        json.dump(out, f, indent=2)
    with open(os.path.join(out_dir, "factors.md"), "w") as f:
        f.write(factors_markdown(out))
    plot_cells(out, os.path.join(out_dir, "cells.png"))
    print(factors_markdown(out))


def decide(scores: dict, iqm: dict) -> dict:
    """The README's pre-registered decision rule on validation numbers: the with-encoder form of
    highest IQM and P(it > twin_v) (rule 1), P(ensemble > ensemble_v) with the encoder (rule 2),
    and the chosen default against the best memoryless cell (the issue's "no longer costs")."""
    from pipeline.evaluation.reliable import improvement

    def best(recipe: str) -> str:
        cells = [label(recipe, f) for f in FORMS if label(recipe, f) in iqm]
        return max(cells, key=lambda m: iqm[m]["IQM"][0])

    top, paper = best("meta_sac"), label("meta_sac", "twin_v")
    rule1 = improvement(scores, [(top, paper, "rule 1")])[0] if top != paper else None
    default = top if rule1 is not None and rule1["P"][1] > 0.5 else paper
    ensemble, ensemble_v = label("meta_sac", "ensemble"), label("meta_sac", "ensemble_v")
    rule2 = improvement(scores, [(ensemble, ensemble_v, "rule 2")])[0]
    memoryless = best("part_sac")
    level = improvement(scores, [(default, memoryless, "default vs the best memoryless cell")])[0]
    return {"best_with_encoder": top, "rule1": rule1, "default": default, "rule2": rule2,
            "meta_redq": ensemble if rule2["P"][1] > 0.5 else ensemble_v,
            "best_memoryless": memoryless, "default_vs_best_memoryless": level}


def _p(entry: dict) -> str:
    p, low, high = entry["P"]
    return f"{p:.2f} [{low:.2f}, {high:.2f}]"


def factors_markdown(out: dict) -> str:
    splits = list(out["splits"])
    lines = ["MELV IQM [95 % CI] per cell (rliable, stratified bootstrap over runs x cells)", "",
             "| cell | runs | " + " | ".join(splits) + " | loop (min, mean) | step in the loop (ms) |",
             "|---|---|" + "---|" * len(splits) + "---|---|"]
    for r in ENCODERS:
        for form in FORMS:
            name = label(r, form)
            ivs = [out["splits"][s]["iqm"].get(name) for s in splits]
            if not any(ivs):
                continue
            runs = next(iv["runs"] for iv in ivs if iv)
            cellv = [f"{iv['IQM'][0]:.3f} [{iv['IQM'][1]:.3f}, {iv['IQM'][2]:.3f}]" if iv else "-"
                     for iv in ivs]
            wall = out["wall"].get(name, {"loop_s": [], "step_ms": []})
            loop = f"{sum(wall['loop_s']) / len(wall['loop_s']) / 60:.1f}" if wall["loop_s"] else "-"
            step = f"{sum(wall['step_ms']) / len(wall['step_ms']):.1f}" if wall["step_ms"] else "-"
            lines.append(f"| {name} | {runs} | " + " | ".join(cellv) + f" | {loop} | {step} |")
    lines += ["", "P(X > Y) [95 % CI] for each factor (verdict: X above / Y above / inconclusive)", "",
              "| factor | X | Y | " + " | ".join(splits) + " |", "|---|---|---|" + "---|" * len(splits)]
    claims = dict.fromkeys(p["claim"] for s in splits for p in out["splits"][s]["pairs"])
    for claim in claims:
        by = {s: next((p for p in out["splits"][s]["pairs"] if p["claim"] == claim), None) for s in splits}
        any_p = next(p for p in by.values() if p)
        cellv = [f"{_p(p)} {p['verdict']}" if p else "-" for p in by.values()]
        lines.append(f"| {claim} | {any_p['x']} | {any_p['y']} | " + " | ".join(cellv) + " |")
    if "decision" in out:
        d = out["decision"]
        versus = d["default_vs_best_memoryless"]
        rule1 = f"; P(it > twin_v) {_p(d['rule1'])}" if d["rule1"] else ""
        lines += ["", "The decision rule (validation only):", "",
                  f"- rule 1: the best with-encoder cell is {d['best_with_encoder']}{rule1}: "
                  f"default {d['default']}",
                  f"- rule 2: P(ensemble > ensemble_v) with the encoder {_p(d['rule2'])}: "
                  f"Ref+MetaREDQ {d['meta_redq']}",
                  f"- the default against the best memoryless cell ({d['best_memoryless']}): P "
                  f"{_p(versus)}, {versus['verdict']}"]
    return "\n".join(lines) + "\n"


def table(runs_dir: str, preset: str = PRESET) -> str:
    """The README's rows of the finished runs, in the order they ran."""
    rows = ["| run | commit | train / validation / test MELV "
            "| training loop (what ran beside it: `beside.md`) |", "|---|---|---|---|"]
    for d in run_dirs(runs_dir, range(100), preset):
        path = os.path.join(d, "results.json")
        if not os.path.isfile(path):
            continue
        with open(path) as f:
            res = json.load(f)
        melv = [res["summary"][f"{split}/{res['method']}"]["MELV"]
                for split in ("train", "validation", "test")]
        rows.append(f"| `{os.path.basename(d)}` | `{res['commit'][:7]}` | "
                    + " / ".join(f"{m:.3f}" for m in melv) + f" | {res['wall_s']['train']:,.0f} s |")
    return "\n".join(rows)


def plot_cells(out: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    splits = list(out["splits"])
    names = [label(r, f) for r in ENCODERS for f in FORMS]
    fig, axes = plt.subplots(1, len(splits), figsize=(5 * len(splits), 4.5), sharey=True,
                             layout="constrained")
    for ax, split in zip(axes, splits):
        for i, name in enumerate(names):
            iv = out["splits"][split]["iqm"].get(name)
            if iv is None:
                continue
            p, low, high = iv["IQM"]
            color = "C0" if name.startswith(ENCODERS["meta_sac"]) else "C3"
            ax.errorbar(p, i, xerr=[[p - low], [high - p]], fmt="o", color=color, capsize=3)
        ax.set_yticks(range(len(names)), names)
        ax.set_xlabel("MELV IQM (95 % CI)")
        what = {"train": "training joints, Fig. 3's cases", "validation": "training joints, other angles",
                "test": "hind-leg joints, Fig. 3's cases"}.get(split, split)
        ax.set_title(f"{split} ({what})")
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle("Critic study on the A1, quick preset: V or none x 2 or 10 Q nets, "
                 "with and without the encoder")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=["train", "report", "table"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--runs-dir", default=os.path.join(HERE, "runs"))
    parser.add_argument("--preset", default=PRESET)
    parser.add_argument("--out", default=HERE, help="where report writes (default: this folder)")
    args = parser.parse_args()
    if args.what == "train":
        train(args.runs_dir, args.seeds, args.preset)
    elif args.what == "table":
        print(table(args.runs_dir, args.preset))
    else:
        report(args.runs_dir, args.preset, args.out)


if __name__ == "__main__":
    main()
