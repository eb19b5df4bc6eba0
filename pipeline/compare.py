"""Compare methods over training seeds: Figs. 3, 4 and 6 and Table V of the paper.

    python -m pipeline.compare --runs runs/A runs/B ... --out DIR
    python -m pipeline.compare --train [--recipes meta_sac part_sac ...] [--seeds 0 1 2]
        [--preset quick] [--parallel 1] [--runs-dir runs/comparison] [--robot lite3 --urdf FILE] --out DIR

Each run folder holds a recipe's ``config.json`` and ``results.json`` (and
``metrics.csv`` and ``checkpoints/last.pt`` when it learned). ``--train`` first runs
every recipe at the preset for each seed, ``--parallel`` processes at a time, and
skips a run whose ``results.json`` exists; a run killed before it finished resumes
from its ``checkpoints/last.pt``, so a killed comparison loses only the work since
each run's last checkpoint. Writes into DIR:

* ``comparison.json``: per method, task, split and case, MELV and MERP over training
  seeds (median, min, max, values); the runs behind each method; what is missing;
* ``fig3_bars.png`` (medians, min-max bars), ``fig4_learning.png`` (episode return
  over training, mean and min-max over seeds), ``fig6_boxes.png`` (MELV and MERP per
  stuck joint over seeds and cases);
* ``summary.md``: the headline table (mean over cells of the medians, with the seed
  spread of single-run means) and MELV by stuck-joint type;
* ``inference.md`` and ``comparison.json["inference"]``: one policy step per method on
  this CPU (Table V), measured in this run;
* ``reliable.md``, ``reliable_profiles.png`` and ``comparison.json["reliable"]``: the field's
  statistics (rliable): IQM with stratified bootstrap 95 % intervals over runs and cells,
  the probability of improvement for each pair the paper compares, performance profiles;
* ``claims.md`` and ``comparison.json["claims"]``: each of the paper's claims about these
  methods with our figure and its interval, and holds, fails or inconclusive
  (``pipeline/evaluation/claims.py``);
* ``costs.md`` and ``comparison.json["costs"]``: each run's recorded wall time (training
  loop, evaluation, diagnostics), summed per method and over the comparison.
"""

from __future__ import annotations

import sys

from pipeline.cli import BAD_INPUT, ArgumentParser, CliError, fail
from pipeline.evaluation.compare import compare, format_summary, train_all
from pipeline.evaluation.methods import recipe_names
from pipeline.world.robots import make_robot


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m pipeline.compare", description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", nargs="*", default=[], help="run folders to compare")
    parser.add_argument("--out", required=True)
    parser.add_argument("--train", action="store_true", help="run the recipes first (see --recipes)")
    recipes = recipe_names()
    parser.add_argument("--recipes", nargs="+", default=list(recipes))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--preset", default="quick")
    parser.add_argument("--parallel", type=int, default=1,
                        help="recipe processes at a time (on 2 cores keep 1: two at once ran ~10x slower)")
    parser.add_argument("--runs-dir", default="runs/comparison")
    parser.add_argument("--inference-calls", type=int, default=300)
    parser.add_argument("--allow-mixed", nargs="+", default=[], metavar="FIELD",
                        help="config fields (or 'commit') the runs may differ in beyond their methods; "
                             "the summary names them")
    parser.add_argument("--robot", default="a1", help="the robot every trained recipe runs (--train)")
    parser.add_argument("--urdf", default=None, help="its URDF (lite3: or LITE3_URDF)")
    args = parser.parse_args(argv)
    try:
        unknown = [r for r in args.recipes if r not in recipes]
        if unknown:
            raise CliError(f"unknown recipes {unknown}; valid choices: {', '.join(recipes)}")
        if args.parallel < 1:
            raise CliError("--parallel must be a positive integer")
        dirs = list(args.runs)
        if args.train:
            make_robot(args.robot, args.urdf)  # a bad robot or URDF: one line before any run starts
            extra = ["--robot", args.robot] + (["--urdf", args.urdf] if args.urdf else [])
            dirs += train_all(args.recipes, args.seeds, args.preset, args.parallel, args.runs_dir, extra)
        if not dirs:
            raise CliError("no runs to compare; give --runs DIR ... or --train")
        result = compare(dirs, args.out, inference_calls=args.inference_calls,
                         allow_mixed=tuple(args.allow_mixed))
    except BAD_INPUT as err:
        return fail(err)
    print(format_summary(result))
    print(f"wrote {args.out}/comparison.json, summary.md, reliable.md, claims.md, costs.md, inference.md and "
          "the figures (fig3_bars.png, fig4_learning.png, fig6_boxes.png, reliable_profiles.png)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
