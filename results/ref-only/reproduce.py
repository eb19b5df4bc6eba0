"""Rerun the committed Ref-Only table (18 rollouts) into DEST and check it against the files here.

    .venv/bin/python results/ref-only/reproduce.py [--dest runs/ref-only-check] [--urdf PATH]

Each folder of ``results/ref-only/`` is one ``python -m pipeline.rollout --policy ref-only``
call (robot a1 or lite3, healthy or one stuck joint). This reruns every one of them and
compares, exactly, every number its ``metrics.json`` and ``rollout.npz`` committed (keys
added since, such as ``fault``, are not compared). Exit 0 when all 18 match.
"""

from __future__ import annotations

import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)

from pipeline import rollout  # noqa: E402
from pipeline.cli import ArgumentParser  # noqa: E402

DEFAULT_URDF = os.path.join(os.path.dirname(ROOT), "shared", "robots", "lite3", "urdf", "Lite3.urdf")


def same(committed, new, path: str, diffs: list[str]) -> None:
    """Every value of ``committed`` equals ``new`` (dicts: the committed keys only)."""
    if isinstance(committed, dict):
        for k, v in committed.items():
            if k not in new:
                diffs.append(f"{path}.{k} missing")
            else:
                same(v, new[k], f"{path}.{k}", diffs)
    elif committed != new:
        diffs.append(f"{path}: committed {committed!r}, now {new!r}")


def main() -> int:
    parser = ArgumentParser(prog="results/ref-only/reproduce.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--dest", default=os.path.join(ROOT, "runs", "ref-only-check"))
    parser.add_argument("--urdf", default=os.environ.get("LITE3_URDF", DEFAULT_URDF))
    args = parser.parse_args()
    failures = 0
    names = sorted(d for d in os.listdir(HERE) if os.path.isdir(os.path.join(HERE, d)))
    for name in names:
        robot, _, case = name.partition("-")
        argv = ["--policy", "ref-only", "--robot", robot, "--out", os.path.join(args.dest, name)]
        if robot == "lite3":
            argv += ["--urdf", args.urdf]
        if case != "healthy":
            joint, angle = case.split("@")
            argv += ["--stuck", f"{joint}={angle}"]
        if rollout.main(argv) != 0:
            return 2
        diffs: list[str] = []
        with open(os.path.join(HERE, name, "metrics.json")) as f, \
                open(os.path.join(args.dest, name, "metrics.json")) as g:
            same(json.load(f), json.load(g), "metrics", diffs)
        old, new = np.load(os.path.join(HERE, name, "rollout.npz")), np.load(
            os.path.join(args.dest, name, "rollout.npz"))
        for key in old.files:
            if key not in new.files or not np.array_equal(old[key], new[key]):
                diffs.append(f"rollout.npz[{key}] differs")
        failures += bool(diffs)
        print(f"{name}: {'identical' if not diffs else 'DIFFERS: ' + '; '.join(diffs[:5])}")
    print(f"{len(names) - failures} of {len(names)} identical")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
