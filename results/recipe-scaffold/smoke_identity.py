"""Every recipe's smoke run from two checkouts, compared: the redesign of issue 31 must leave
each run's ``results.json`` bit-identical (the sync collector; wall times and paths aside).

    python results/recipe-scaffold/smoke_identity.py --before DIR --after DIR --out DIR

DIR is a checkout of the project (a ``git worktree`` at the commit to compare). Each recipe
runs there with ``--preset smoke`` (no logger; the meta-SAC family's smoke preset collects
with ``sync``), one at a time, with this interpreter. Prints one line per recipe and writes
``identity.json``; exits 1 when any recipe differs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

VOLATILE = ("wall_s", "run", "dataset", "experts", "commit")  # time, names, paths, provenance


def recipes(checkout: Path) -> list[str]:
    return sorted(p.stem for p in (checkout / "recipes").glob("*.py") if not p.stem.startswith("_"))


def run(checkout: Path, recipe: str, out: Path) -> tuple[dict | None, float, str]:
    source = (checkout / "recipes" / f"{recipe}.py").read_text()
    argv = [sys.executable, f"recipes/{recipe}.py", "--preset", "smoke", "--runs-dir", str(out / "runs"),
            "--run-name", recipe]
    argv += ["--experts-dir", str(out / "experts")] if "experts_dir" in source else []
    started = time.perf_counter()
    # The checkout first on the path: an editable install of the project (make test's) would
    # otherwise give every checkout's recipes the working tree's library, since the recipes stopped
    # editing sys.path when they became a package.
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    proc = subprocess.run(argv, cwd=checkout, capture_output=True, text=True, env=env)
    seconds = time.perf_counter() - started
    path = out / "runs" / recipe / "results.json"
    if proc.returncode != 0 or not path.is_file():
        return None, seconds, proc.stderr.strip().splitlines()[-1:] or ["no output"]
    results = json.loads(path.read_text())
    return {k: v for k, v in results.items() if k not in VOLATILE}, seconds, ""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--before", type=Path, required=True)
    parser.add_argument("--after", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    names = sorted(set(recipes(args.before)) | set(recipes(args.after)))
    report, same_all = {}, True
    for name in names:
        before = run(args.before.resolve(), name, args.out.resolve() / "before")
        after = run(args.after.resolve(), name, args.out.resolve() / "after")
        same = before[0] is not None and before[0] == after[0]
        same_all &= same
        report[name] = {"identical": same, "seconds_before": round(before[1], 1),
                        "seconds_after": round(after[1], 1), "error": before[2] or after[2] or None}
        print(f"{name:22s} {'identical' if same else 'DIFFERS'}  ({before[1]:.0f} s / {after[1]:.0f} s)"
              + (f"  {report[name]['error']}" if report[name]["error"] else ""), flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "identity.json").write_text(json.dumps(report, indent=2))
    return 0 if same_all else 1


if __name__ == "__main__":
    sys.exit(main())
