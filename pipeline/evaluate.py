"""Evaluate Ref-Only and any recipe's checkpoint on every train and test task at Fig. 3's two cases.

    python -m pipeline.evaluate --checkpoint runs/<run>/checkpoints/last.pt [--seeds 0 1 2] [--out DIR]
    python -m pipeline.evaluate --checkpoint ... --diagnose [--per-task 25] [--seeds 0]
    python -m pipeline.evaluate --checkpoint ... --onset 3 [--selection online]

Writes ``results.json`` (one record per task, split, case and method with MELV and
MERP over seeds, plus the recognizer's accuracy and confusion matrix), Fig. 3-style
bar charts (``fig3_bars.png``) and the confusion matrix (``recognizer_confusion.png``, for a
policy with a recognizer).
Ref-Only is deterministic (the RAG reads clean contacts), so it runs once per case.

``--diagnose`` runs the selection module's diagnostics instead (``diagnostics.json``): the
recognizer per leg and a probe of the task from z on fresh Algorithm-2 contexts, the KL per
latent dimension, and MELV/MERP with z or the reference leg ablated on the training tasks
(``--seeds`` are the ablations' evaluation seeds).
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys

from pipeline.cli import BAD_INPUT, ArgumentParser, CliError, fail, finite_float
from pipeline.cli.args import add_selection_args, selection_from_args
from pipeline.evaluation.evaluate import evaluate, format_table, write_results


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m pipeline.evaluate", description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", default=None, help="default: the run folder of the checkpoint")
    parser.add_argument("--urdf", default=None, help="URDF path for lite3 runs")
    parser.add_argument("--diagnose", action="store_true",
                        help="the selection module's diagnostics instead of the evaluation table")
    parser.add_argument("--per-task", type=int, default=25,
                        help="--diagnose: fresh contexts per training task")
    parser.add_argument("--onset", type=finite_float("onset"), default=None,
                        help="every cell's fault strikes this many seconds into the episode (a stuck joint "
                             "locks where it is then); the full study: python -m pipeline.onset")
    add_selection_args(parser)
    args = parser.parse_args(argv)
    if args.per_task < 2:
        parser.error(f"per-task {args.per_task} is out of range; valid: at least 2")
    from pipeline.evaluation.policies import META_SAC, load_policy

    try:
        policy = load_policy(args.checkpoint, urdf=args.urdf)
    except BAD_INPUT as err:
        return fail(err)
    robot, cfg = policy.robot, policy.spec
    out = args.out or os.path.dirname(os.path.dirname(os.path.abspath(args.checkpoint)))
    if args.diagnose:
        if policy.family != META_SAC:
            return fail(ValueError(f"{args.checkpoint} is a {policy.family} checkpoint ({policy.method}): "
                                   "it has no selection module to diagnose"))
        return _diagnose(policy.agent, robot, cfg, args, out)
    env_config = dataclasses.replace(cfg.eval_env_config(), onset_seconds=args.onset)
    try:
        if args.onset is not None and not 0.0 <= args.onset < env_config.episode_seconds:
            raise CliError(f"onset {args.onset} s is out of range; valid: 0 to less than the evaluation's "
                           f"{env_config.episode_seconds} s episodes")
        online = selection_from_args(args)
        if online is not None:
            policy.online_controller([], online)  # one line for a policy without a selection module
    except BAD_INPUT as err:
        return fail(err)

    def controller(legs):
        return policy.online_controller(legs, online) if online else policy.controller(legs, env_config)

    results = evaluate(policy.agent, robot, **{**cfg.evaluation(), "env_config": env_config},
                       seeds=tuple(args.seeds), method=policy.method, residual=policy.residual,
                       residual_bound=policy.residual_bound,
                       adapt_steps=int(cfg.config.get("adapt_steps", 50)),  # recorded in results.json
                       controller=controller)
    results.update({"onset_seconds": args.onset, "selection": args.selection})
    write_results(results, out, f"{robot.name}: {os.path.basename(out)}")
    print(format_table(results, out))
    return 0


def _diagnose(agent, robot, spec, args, out: str) -> int:
    from pipeline.evaluation.diagnostics import diagnose, format_diagnostics
    from pipeline.world.errors import RunFailure

    if not spec.method_kwargs()["use_context"]:
        method = spec.method
        return fail(ValueError(f"{args.checkpoint} is a {method} checkpoint: it has no selection module "
                               "to diagnose (its recipe sets use_context False)"))
    try:
        result = diagnose(agent, spec, robot, per_task=args.per_task, ablation_seeds=tuple(args.seeds),
                          show_progress=True)
    except RunFailure as err:
        return fail(err)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "diagnostics.json"), "w") as f:
        json.dump(result, f, indent=2)
    print(format_diagnostics(result))
    print(f"written: {os.path.join(out, 'diagnostics.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
