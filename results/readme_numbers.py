"""The README's headline and results table, rendered from the committed result files.

    python results/readme_numbers.py           # exit 1 and one line per number that differs
    python results/readme_numbers.py --write   # rewrite those numbers in README.md

Every number of the results table (runs, A1 test MELV IQM with its 95 % interval, MERP, Lite3 test
MELV) comes from ``results/comparison-quick/comparison.json`` and
``results/comparison-quick-lite3/comparison.json`` (``reliable.splits.test.aggregates``, ``summary``);
the ``make train`` row and the headline's four numbers from
``results/critic-study/make-train/make-train-twin/results.json``. The words around them stay as written.
``tests/test_readme_numbers.py`` fails when the README differs from its render.
"""

from __future__ import annotations

import argparse
import functools
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
A1 = ROOT / "results" / "comparison-quick" / "comparison.json"
LITE3 = ROOT / "results" / "comparison-quick-lite3" / "comparison.json"
MAKE_TRAIN = ROOT / "results" / "critic-study" / "make-train" / "make-train-twin" / "results.json"
HEADER = "| method | what it is | A1 runs | A1 test MELV | A1 test MERP | Lite3 test MELV |"
BASELINE = "Ref-Only"
METHOD = "Ref+MetaRL"


@functools.cache
def _load(path: Path) -> dict:
    """Each result file read once per process (every table row reads the same three)."""
    return json.loads(path.read_text())


def _interval(aggregate: dict) -> str:
    point, low, high = aggregate["IQM"]
    return f"{point:.3f} [{low:.3f}, {high:.3f}]"


def _comparison(path: Path) -> tuple[dict, dict]:
    data = _load(path)
    return data["reliable"]["splits"]["test"]["aggregates"], data["summary"]


def row_cells(label: str, lite3_mark: str = "") -> dict[str, str]:
    """The numeric cells of one table row (by column name) for the method ``label``."""
    if "make train" in label:
        summary = _load(MAKE_TRAIN)["summary"][f"test/{METHOD}"]
        return {"A1 runs": "1", "A1 test MELV": f"**{summary['MELV']:.3f}** (mean)",
                "A1 test MERP": f"{summary['MERP']:.3f}", "Lite3 test MELV": "-"}
    a1, a1_summary = _comparison(A1)
    lite3, _ = _comparison(LITE3)
    if label not in a1:
        raise KeyError(f"{label} is not a method of {A1.relative_to(ROOT)}; valid: {', '.join(a1)}")
    aggregate = a1[label]
    if label == BASELINE:  # deterministic: one episode per cell, so the interval is a point
        melv = f"{aggregate['IQM'][0]:.3f} (mean {aggregate['mean'][0]:.3f})"
        other = f"{lite3[label]['IQM'][0]:.3f}" if label in lite3 else "-"
    else:
        melv = _interval(aggregate)
        other = _interval(lite3[label]) + lite3_mark if label in lite3 else "-"
    return {"A1 runs": str(aggregate["runs"]), "A1 test MELV": melv,
            "A1 test MERP": f"{a1_summary[label]['test']['MERP_mean_of_medians']:.3f}",
            "Lite3 test MELV": other}


HEADLINE = {
    r"Ref\+MetaRL reaches test MELV \*\*([0-9]+\.[0-9]+)\*\*": ("method", "MELV"),
    r"against \*\*([0-9]+\.[0-9]+)\*\* for the RAG alone": ("baseline", "MELV"),
    r"MERP is ([0-9]+\.[0-9]+) against": ("method", "MERP"),
    r"MERP is [0-9.]+ against ([0-9]+\.[0-9]+)": ("baseline", "MERP"),
}
"""The headline's numbers: a pattern around each, and which of ``make train``'s figures it is."""


def render(readme: str) -> tuple[str, list[str]]:
    """(the README with every rendered number put in, one line per number that differed)."""
    lines, differences = readme.split("\n"), []
    if HEADER not in lines:
        raise SystemExit(f"README.md has no results table (its header: {HEADER})")
    columns = [c.strip() for c in HEADER.strip("|").split("|")]
    start = lines.index(HEADER) + 2
    for i in range(start, len(lines)):
        if not lines[i].startswith("|"):
            break
        cells = [c.strip() for c in lines[i].strip().strip("|").split("|")]
        label = cells[0]
        mark = "*" if cells[columns.index("Lite3 test MELV")].endswith("*") else ""
        for column, value in row_cells(label, mark).items():
            j = columns.index(column)
            if cells[j] != value:
                differences.append(f"results table, {label}, {column}: README {cells[j]!r}, files {value!r}")
                cells[j] = value
        lines[i] = "| " + " | ".join(cells) + " |"
    text = "\n".join(lines)
    summary = _load(MAKE_TRAIN)["summary"]
    figures = {"method": summary[f"test/{METHOD}"], "baseline": summary[f"test/{BASELINE}"]}
    for pattern, (who, metric) in HEADLINE.items():
        found = re.search(pattern, text)
        if found is None:
            differences.append(f"headline: no match for {pattern!r}")
            continue
        value = f"{figures[who][metric]:.3f}"
        if found.group(1) != value:
            differences.append(f"headline, {who} test {metric}: README {found.group(1)}, files {value}")
            text = text[:found.start(1)] + value + text[found.end(1):]
    return text, differences


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help="rewrite the differing numbers in README.md")
    args = parser.parse_args(argv)
    path = ROOT / "README.md"
    text, differences = render(path.read_text())
    for line in differences:
        print(line)
    if args.write and differences:
        path.write_text(text)
        return 0
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main())
