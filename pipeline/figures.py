"""Draw the paper's scenario figures from the runs they need, training the missing ones first.

    python -m pipeline.figures fig5|fig8|fig9|fig10|fig11|fig12|all [...] [--train] [--preset quick]
        [--seed 0] [--runs-dir runs/figures] --out DIR

Each figure (``pipeline.evaluation.scenarios.SCENARIOS``) names the recipe runs it reads
(``FigureRun``); they live in ``--runs-dir`` under the comparison harness's names
(``<recipe>__<preset>__seed<N>``, plus a tag such as ``__diagonal``).
With ``--train`` the missing ones are trained first, one at a time, a killed run resuming from
its checkpoint; without it a missing run is one error line and exit 2. Fig. 11 reads only each
run's ``results.json`` (``NEEDS_CHECKPOINT``), so runs whose small files were kept count as
finished. ``--seed N`` reads (and trains) every model at training seed N instead of the
figures' seed 0: a second seed's figure.
"""

from __future__ import annotations

import dataclasses
import os
import sys

from pipeline.cli import BAD_INPUT, ArgumentParser, CliError, fail
from pipeline.evaluation.scenarios import SCENARIOS
from pipeline.evaluation.scenarios.runs import train_missing


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m pipeline.figures", description=__doc__.split("\n\n")[0])
    parser.add_argument("figure", nargs="+", choices=[*SCENARIOS, "all"], help="one or more figures, or all")
    parser.add_argument("--train", action="store_true", help="train the runs that are missing first")
    parser.add_argument("--preset", default="quick", choices=["smoke", "quick", "paper"])
    parser.add_argument("--seed", type=int, default=0, help="training seed of every model the figures read")
    parser.add_argument("--runs-dir", default=os.path.join("runs", "figures"))
    parser.add_argument("--out", required=True, help="where the PNG and JSON of each figure go")
    args = parser.parse_args(argv)
    names = list(SCENARIOS) if "all" in args.figure else list(dict.fromkeys(args.figure))
    try:
        if args.seed < 0:
            raise CliError(f"--seed {args.seed} is negative; valid: a training seed, 0 or more")
        for name in names:
            runs = {key: dataclasses.replace(run, seed=args.seed)
                    for key, run in SCENARIOS[name].RUNS.items()}
            checkpoint = getattr(SCENARIOS[name], "NEEDS_CHECKPOINT", True)
            if args.train:
                train_missing(runs.values(), args.preset, args.runs_dir, checkpoint=checkpoint)
            run_dirs = {key: run.folder(args.preset, args.runs_dir) for key, run in runs.items()}
            missing = [run.folder(args.preset, args.runs_dir) for run in runs.values()
                       if not run.finished(args.preset, args.runs_dir, checkpoint=checkpoint)]
            if missing:
                raise CliError(f"{name} needs the finished run(s) {', '.join(missing)}; "
                               "train them with --train (or point --runs-dir at them)")
            summary = SCENARIOS[name].draw(run_dirs, args.out)
            print(f"{name} -> {args.out}: {summary['headline']}")
    except BAD_INPUT as err:
        return fail(err)
    return 0


if __name__ == "__main__":
    sys.exit(main())
