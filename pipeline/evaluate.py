"""Evaluate Ref-Only and Ref+MetaRL on every train and test task at Fig. 3's two cases.

    python -m pipeline.evaluate --checkpoint runs/<run>/checkpoints/last.pt [--seeds 0 1 2] [--out DIR]

Writes ``results.json`` (one record per task, split, case and method with MELV and
MERP over seeds, plus the recognizer's accuracy and confusion matrix), Fig. 3-style
bar charts (``fig3_bars.png``) and the confusion matrix (``recognizer_confusion.png``, for a
policy with a recognizer).
Ref-Only is deterministic (the RAG reads clean contacts), so it runs once per case.
"""

from __future__ import annotations

import os
import sys

from pipeline.cli import BAD_INPUT, ArgumentParser, fail
from pipeline.evaluation.evaluate import evaluate, format_table, write_results


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m pipeline.evaluate", description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", default=None, help="default: the run folder of the checkpoint")
    parser.add_argument("--urdf", default=None, help="URDF path for lite3 runs")
    args = parser.parse_args(argv)
    from pipeline.learn.runspec import agent_from_checkpoint

    try:
        agent, robot, cfg = agent_from_checkpoint(args.checkpoint, urdf=args.urdf)
    except BAD_INPUT as err:
        return fail(err)
    out = args.out or os.path.dirname(os.path.dirname(os.path.abspath(args.checkpoint)))
    results = evaluate(agent, robot, splits=cfg.splits(), env_config=cfg.eval_env_config(),
                       seeds=tuple(args.seeds), **cfg.method_kwargs())
    write_results(results, out, f"{robot.name}: {os.path.basename(out)}")
    print(format_table(results, out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
