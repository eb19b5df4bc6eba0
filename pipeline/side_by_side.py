"""Put comparisons side by side: per method, each comparison's MELV and MERP with the seed range.

    python -m pipeline.side_by_side A1=results/comparison-quick Lite3=results/comparison-quick-lite3 \
        [--split test|train] [--common] [--out FILE.md]

Each LABEL=DIR names a folder written by ``python -m pipeline.compare`` (its ``comparison.json``).
Prints the markdown table; ``--out`` also writes it. ``--common`` keeps only the methods that
every comparison has.
"""

from __future__ import annotations

import os
import sys

from pipeline.cli import BAD_INPUT, ArgumentParser, CliError, fail
from pipeline.evaluation.side_by_side import load_comparison, side_by_side_markdown


def _labelled(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        label, sep, folder = item.partition("=")
        if not sep or not label or not folder:
            raise CliError(f"{item!r} is not LABEL=DIR (e.g. A1=results/comparison-quick)")
        if label in out:
            raise CliError(f"label {label!r} given twice")
        out[label] = folder
    return out


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m pipeline.side_by_side", description=__doc__.split("\n\n")[0])
    parser.add_argument("comparisons", nargs="+", metavar="LABEL=DIR")
    parser.add_argument("--split", default="test", choices=["test", "train"])
    parser.add_argument("--common", action="store_true",
                        help="only the methods every comparison has (no rows of '-')")
    parser.add_argument("--out", default=None, help="also write the table to this file")
    args = parser.parse_args(argv)
    try:
        folders = _labelled(args.comparisons)
        comparisons = {label: load_comparison(folder) for label, folder in folders.items()}
    except BAD_INPUT as err:
        return fail(err)
    table = side_by_side_markdown(comparisons, args.split, common=args.common)
    if args.out:
        tmp = f"{args.out}.tmp"
        with open(tmp, "w") as f:
            f.write(table)
        os.replace(tmp, args.out)
    print(table, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
