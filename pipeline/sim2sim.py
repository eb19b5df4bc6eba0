"""Sim-to-sim: an exported policy and Ref-Only on Fig. 3's 16 cells in PyBullet and MuJoCo.

    python -m pipeline.sim2sim --onnx runs/mine/onnx --out DIR [--seeds 0 1 2] [--seconds 10]

The policy runs through the deploy loop (ONNX, noise, filter, ramp, Algorithm 2), unchanged
between the engines. Writes ``sim2sim.json`` (every episode, the per-cell table, the checks),
``sim2sim.md`` (the table: MELV and MERP per cell and engine, and the ratio MuJoCo/PyBullet)
and ``sim2sim.png`` (MELV per cell, both engines, both methods).
"""

from __future__ import annotations

import json
import os
import sys

from tqdm import tqdm

from pipeline.cli import BAD_INPUT, ArgumentParser, CliError, fail, finite_float


def format_table(result: dict, summary: dict) -> str:
    lines = ["| split | cell | method | PyBullet MELV / MERP | MuJoCo MELV / MERP | MELV ratio "
             "| falls (PB / MJ) |", "|---|---|---|---|---|---|---|"]
    for r in result["table"]:
        pb, mj = r["pybullet"], r["mujoco"]
        ratio = "-" if r.get("MELV_ratio") is None else f"{r['MELV_ratio']:.2f}"
        cell = r["task"] if r["split"] == "healthy" else f"{r['task']} ({r['case']})"
        lines.append(f"| {r['split']} | {cell} | {r['method']} | {pb['MELV']:.3f} / {pb['MERP']:.3f} | "
                     f"{mj['MELV']:.3f} / {mj['MERP']:.3f} | {ratio} | {pb['falls']} / {mj['falls']} |")
    lines.append("")
    healthy = summary["healthy_ref_only_MELV"]
    lines.append(f"Healthy Ref-Only MELV: PyBullet {healthy['pybullet']:.3f}, MuJoCo {healthy['mujoco']:.3f} "
                 f"(ratio {summary['healthy_ratio']:.2f}; target at least 0.8).")
    falls = summary["ref_only_falls_in_mujoco_only"]
    lines.append(f"Ref-Only cells that fall in MuJoCo only: {', '.join(falls) if falls else 'none'}.")
    beats = summary["policy_beats_ref_only_in_mujoco_test_cells"]
    lines.append(f"The policy beats Ref-Only in MuJoCo on {len(beats)} of {summary['test_cells']} test cells "
                 "(target at least 6 of 8).")
    return "\n".join(lines)


def plot(result: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    rows = [r for r in result["table"] if r["split"] != "healthy"]
    cells = list(dict.fromkeys(f"{r['task']}\n({r['case']})" for r in rows))
    fig, ax = plt.subplots(figsize=(13, 4.8), layout="constrained")
    x = np.arange(len(cells))
    series = [("Ref-Only", "pybullet", "tab:gray", None), ("Ref-Only", "mujoco", "tab:gray", "//"),
              ("policy", "pybullet", "tab:red", None), ("policy", "mujoco", "tab:red", "//")]
    for k, (method, engine, color, hatch) in enumerate(series):
        by_cell = {f"{r['task']}\n({r['case']})": r[engine]["MELV"] for r in rows if r["method"] == method}
        values = [by_cell[c] for c in cells]
        ax.bar(x + (k - 1.5) * 0.2, values, 0.2, color=color, hatch=hatch, edgecolor="black", linewidth=0.4,
               alpha=0.9 if engine == "pybullet" else 0.55, label=f"{method}, {engine}")
    ax.set_xticks(x, cells, fontsize=8)
    ax.set_ylabel("MELV (mean over evaluation seeds)")
    ax.set_title(f"Sim-to-sim: the same ONNX policy and Ref-Only in PyBullet and MuJoCo "
                 f"({len(result['seeds'])} seeds, {result['seconds']:g} s episodes)")
    ax.axvline(7.5, color="black", lw=0.8, ls=":")
    ax.text(3.5, ax.get_ylim()[1] * 0.97, "train tasks", ha="center", va="top")
    ax.text(11.5, ax.get_ylim()[1] * 0.97, "test tasks", ha="center", va="top")
    ax.legend(ncols=4, fontsize=8, loc="lower center", bbox_to_anchor=(0.5, -0.32))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m pipeline.sim2sim", description=__doc__.split("\n\n")[0])
    parser.add_argument("--onnx", required=True, help="a directory written by pipeline.export")
    parser.add_argument("--out", required=True)
    parser.add_argument("--urdf", default=None, help="the robot's URDF, for robots that do not ship one")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--seconds", type=finite_float("seconds"), default=10.0)
    args = parser.parse_args(argv)
    from pipeline.deployment.loop import OnnxPolicy
    from pipeline.deployment.sim2sim import SPLITS, sim2sim, summary
    from pipeline.world.mujoco_sim import require_mujoco
    from pipeline.world.robots import make_robot

    try:
        if not 0.0 < args.seconds <= 600.0:
            raise CliError(f"seconds {args.seconds} is out of range; valid: more than 0, at most 600")
        if os.path.exists(args.out) and not os.path.isdir(args.out):
            raise CliError(f"--out {args.out} exists and is not a directory")
        require_mujoco()
        policy = OnnxPolicy(args.onnx)
        robot = make_robot(policy.config["robot"], args.urdf)
    except BAD_INPUT as err:
        return fail(err)
    episodes = 2 * len(args.seeds) * 2 * sum(len(t) for t in SPLITS.values())
    with tqdm(total=episodes, desc="sim2sim policy episodes", unit="episode", dynamic_ncols=True) as bar:
        result = sim2sim(policy, robot, seeds=tuple(args.seeds), seconds=args.seconds, progress=bar)
    checks = summary(result)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "sim2sim.json.tmp"), "w") as f:
        json.dump({"onnx": args.onnx, **result, "summary": checks}, f, indent=2)
    os.replace(os.path.join(args.out, "sim2sim.json.tmp"), os.path.join(args.out, "sim2sim.json"))
    text = format_table(result, checks)
    with open(os.path.join(args.out, "sim2sim.md"), "w") as f:
        f.write(text + "\n")
    plot(result, os.path.join(args.out, "sim2sim.png"))
    print(text)
    print(f"-> {args.out} (sim2sim.json, sim2sim.md, sim2sim.png)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
