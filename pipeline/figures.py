"""Draw the paper's scenario figures from the runs they need, training the missing ones first.

    python -m pipeline.figures fig5|all [--train] [--preset quick] [--runs-dir runs/figures] --out DIR

Each figure (``pipeline.evaluation.scenarios.SCENARIOS``) names the recipe runs it reads;
they live in ``--runs-dir`` under the comparison harness's names (``<recipe>__<preset>__seed<N>``).
With ``--train`` the missing ones are trained first, one at a time, a killed run resuming from
its checkpoint; without it a missing run is one error line and exit 2.
"""

from __future__ import annotations

import os
import sys

from pipeline.cli import BAD_INPUT, ArgumentParser, CliError, fail
from pipeline.evaluation.compare import run_name, train_all
from pipeline.evaluation.scenarios import SCENARIOS


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m pipeline.figures", description=__doc__.split("\n\n")[0])
    parser.add_argument("figure", choices=[*SCENARIOS, "all"])
    parser.add_argument("--train", action="store_true", help="train the runs that are missing first")
    parser.add_argument("--preset", default="quick", choices=["smoke", "quick", "paper"])
    parser.add_argument("--runs-dir", default=os.path.join("runs", "figures"))
    parser.add_argument("--out", required=True, help="where the PNG and JSON of each figure go")
    args = parser.parse_args(argv)
    names = list(SCENARIOS) if args.figure == "all" else [args.figure]
    try:
        for name in names:
            scenario = SCENARIOS[name]
            recipes = sorted({recipe for recipe, _ in scenario.RUNS})
            seeds = sorted({seed for _, seed in scenario.RUNS})
            if args.train:
                train_all(recipes, seeds, args.preset, 1, args.runs_dir, [])
            run_dirs = {recipe: os.path.join(args.runs_dir, run_name(recipe, args.preset, seed))
                        for recipe, seed in scenario.RUNS}
            missing = [d for d in run_dirs.values()
                       if not os.path.isfile(os.path.join(d, "checkpoints", "last.pt"))
                       or not os.path.isfile(os.path.join(d, "results.json"))]
            if missing:
                raise CliError(f"{name} needs the finished run(s) {', '.join(missing)}; "
                               "train them with --train (or point --runs-dir at them)")
            summary = scenario.draw(run_dirs, args.out)
            print(f"{name} -> {args.out}: {summary['headline']}")
    except BAD_INPUT as err:
        return fail(err)
    return 0


if __name__ == "__main__":
    sys.exit(main())
