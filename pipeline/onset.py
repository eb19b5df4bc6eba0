"""Faults that strike mid-episode: survival, detection delay, recovery and false switches.

    python -m pipeline.onset --checkpoint runs/<run>/checkpoints/last.pt --out DIR
        [--tasks FL_hip FL_knee ...] [--seeds 0 1 2] [--onset-range 2 8] [--seconds 15]
        [--window 50 --every 10 --confidence 0.9 --hold 3]

Every cell (a task at each of Fig. 3's cases; default every task of the run's experiment) runs
with its fault striking at an onset drawn in ``--onset-range`` for Ref-Only, the policy with
Algorithm 2 and with the online selection module; then the same faults from the start, and
healthy episodes for false switches (``pipeline.evaluation.onset``). Writes ``onset.json`` and
``onset_timeline.png`` (a knee and a hip cell around the onset) and prints the summary.
"""

from __future__ import annotations

import json
import os
import sys

from tqdm import tqdm

from pipeline.cli import BAD_INPUT, ArgumentParser, fail, finite_float
from pipeline.cli.args import CliError, add_online_args, online_from_args
from pipeline.evaluation.onset import METHODS


def parse_args(argv):
    parser = ArgumentParser(prog="python -m pipeline.onset", description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", required=True, help="a meta-SAC family checkpoint with a context")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--urdf", default=None, help="URDF path for lite3 runs")
    parser.add_argument("--tasks", nargs="+", default=None,
                        help="default: every task of the run's experiment")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--onset-range", type=finite_float("onset-range"), nargs=2, default=[2.0, 8.0],
                        metavar=("LOW", "HIGH"), help="onset drawn uniformly in [LOW, HIGH) s")
    parser.add_argument("--seconds", type=finite_float("seconds"), default=15.0,
                        help="episode length; at least HIGH + 5 s, so every onset has its 5 s window")
    parser.add_argument("--healthy-per-seed", type=int, default=16)
    parser.add_argument("--healthy-seconds", type=finite_float("healthy-seconds"), default=20.0)
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS,
                        help="the controllers to run (online alone for a sweep of its settings)")
    parser.add_argument("--no-figure", action="store_true", help="skip the timeline figure")
    add_online_args(parser)
    return parser.parse_args(argv)


def _validate(args):
    from pipeline.evaluation.policies import load_policy

    low, high = args.onset_range
    if not 0.0 <= low < high:
        raise CliError(f"onset-range {low} {high} is empty or negative; valid: 0 <= LOW < HIGH")
    if high + 5.0 > args.seconds:
        raise CliError(f"onset-range ends at {high} s but episodes last {args.seconds} s; valid: HIGH + 5 "
                       "<= --seconds (each onset needs its 5 s window)")
    if args.healthy_per_seed < 1 or args.healthy_seconds <= 0:
        raise CliError("healthy-per-seed and healthy-seconds must be positive; valid: at least 1 and "
                       "more than 0")
    online = online_from_args(args)
    policy = load_policy(args.checkpoint, urdf=args.urdf)
    policy.online_controller([], online)  # one line for a policy without a selection module
    every_task = [t for tasks in policy.spec.splits().values() for t in tasks]
    tasks = args.tasks or every_task
    unknown = [t for t in tasks if t not in every_task]
    if unknown:
        raise CliError(f"unknown task {unknown[0]!r} for this run's experiment; valid: "
                       f"{', '.join(every_task)}")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise CliError(f"--out {args.out} exists and is not a directory")
    return policy, tasks, online


def _figure_cells(tasks: list[str]) -> tuple[tuple[str, str], ...]:
    """A knee and a hip cell at case two: the first of each among ``tasks``."""
    picked = [next((t for t in tasks if t.endswith(part)), None) for part in ("_knee", "_hip")]
    return tuple((t, "two") for t in picked if t is not None)


def format_summary(summary: dict) -> str:
    lines = [f"{'method':10} {'survival':>8} {'MELV 5 s':>8} {'MELV after':>10} {'from start':>10} "
             f"{'ratio':>6}"]
    for method, row in summary["methods"].items():
        ratio, start = row.get("recovery_ratio"), row.get("MELV_from_start")
        start = "-" if start is None else f"{start:.3f}"
        ratio = "-" if ratio is None else f"{ratio:.2f}"
        lines.append(f"{method:10} {row['survival']:8.1%} {row['MELV_window']:8.3f} "
                     f"{row['MELV_after']:10.3f} {start:>10} {ratio:>6}")
    for leg, d in summary["detection"].items():
        delay = d["median_delay_s"]
        lines.append(f"detection {leg:4}: {d['detected']}/{d['episodes']} detected, median delay "
                     f"{'never (most missed)' if delay is None else f'{delay:.2f} s'}")
    h = summary["healthy"]
    lines.append(f"healthy: {h['false_switches']} false switches, {h['false_decisions']} false decisions in "
                 f"{h['episodes']} episodes ({h['falls']} falls)")
    targets = summary["targets"].items()
    lines.append("targets: " + ", ".join(f"{k} {'met' if v else 'NOT met'}" for k, v in targets))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        policy, tasks, online = _validate(args)
    except BAD_INPUT as err:
        return fail(err)
    import torch

    from pipeline.evaluation.onset import onset_study, summarize
    from pipeline.evaluation.onset_figure import FILE, plot_onset_timeline

    torch.set_num_threads(1)
    cells = len(tasks) * 2
    # per seed: three onset batches, two from the start, one healthy (the bar counts control steps)
    learned = sum(m != "Ref-Only" for m in args.methods)
    steps_per_seed = ((len(args.methods) + learned) * args.seconds
                      + ("online" in args.methods) * args.healthy_seconds) / 0.02
    bar = tqdm(total=int(len(args.seeds) * steps_per_seed), unit="step", dynamic_ncols=True,
               desc=f"onset study: {cells} cells x {len(args.seeds)} seeds")
    study = onset_study(policy, tasks=tasks, seeds=tuple(args.seeds), onset_range=tuple(args.onset_range),
                        seconds=args.seconds, healthy_seconds=args.healthy_seconds,
                        healthy_per_seed=args.healthy_per_seed, online=online,
                        keep_rollouts=() if args.no_figure else _figure_cells(tasks),
                        methods=tuple(args.methods), progress=bar)
    bar.close()
    summary = summarize(study)
    os.makedirs(args.out, exist_ok=True)
    rollouts = study.pop("rollouts")
    record = {"checkpoint": args.checkpoint, "method": policy.method, **study, "summary": summary}
    tmp = os.path.join(args.out, "onset.json.tmp")
    with open(tmp, "w") as f:
        json.dump(record, f, indent=2)
    os.replace(tmp, os.path.join(args.out, "onset.json"))
    if rollouts:
        title = f"{policy.method} on {policy.robot.name}: a fault strikes mid-stride (seed {args.seeds[0]})"
        plot_onset_timeline(rollouts, os.path.join(args.out, FILE), title)
    print(format_summary(summary))
    print(f"-> {args.out} (onset.json, {FILE})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
