"""The information bound: how well can the fault be read from one state, from the policy's own
input, and from an Algorithm-2 context, on the forward stuck experiment and on a hidden one?

    python results/hidden/information.py [--episodes 6] [--seconds 10] [--out results/hidden]

For each experiment, Ref-Only episodes (the RAG with a zero residual, reference leg FL) with one
faulty joint each, its value drawn from the kind's training range at the curriculum's widest level
(level 4), on the 2-core machine in one batched env per experiment:

* ``forward``: the paper's stuck joints on the four training joints (FL/FR hip, knee);
* ``offset``: an encoder offset on each of the 12 joints (``pipeline/world/faults/offset.py``).

Three inputs, each labelled with the faulty joint:

* ``state``: one clean 37-dim state, every 10th step after the first second;
* ``policy_input``: the same state with Table III's noise, what a memoryless actor reads;
* ``context``: 50 consecutive transitions (s, a, r, s') summarised by the mean and standard
  deviation of s, of s' - s and of r (an Algorithm-2 context's length).

A standardized logistic regression (scikit-learn) is scored by 5-fold cross-validation with the
folds grouped by episode, so no episode is in both the training and the scoring folds. Writes
``information.json`` (accuracy per experiment and input, beside chance) and ``information.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from pipeline.evaluation.episodes import run_episodes
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import FORWARD_TRAIN, task_fault
from pipeline.world.noise import std_vector
from pipeline.world.robots import JOINT_NAMES, make_robot

EXPERIMENTS = {"forward": ("stuck", FORWARD_TRAIN), "offset": ("offset", JOINT_NAMES)}
"""Experiment -> (fault kind, the joints it fails)."""
LEVEL = 4
CONTEXT = 50
SKIP = 50
"""Steps left out at the start (the first second: the gait starts from standing)."""
EVERY = 10


def _states(data: dict) -> np.ndarray:
    return np.concatenate([data[k] for k in ("base_lin_vel", "base_rpy", "base_ang_vel", "q", "dq",
                                             "foot_contact")], 1)


def collect(kind: str, joints, episodes: int, seconds: float, seed: int):
    """Per episode: (its clean states [steps, 37], the label)."""
    rng = np.random.default_rng(seed)
    faults, labels = [], []
    for label, joint in enumerate(joints):
        for _ in range(episodes):
            faults.append(task_fault(joint, LEVEL, rng, kind))
            labels.append(label)
    out = run_episodes(make_robot("a1"), faults, EnvConfig(episode_seconds=seconds), seed=seed)
    return [(_states(d), lab) for (d, _), lab in zip(out, labels)]


def features(episodes, noise_rng: np.random.Generator):
    """(X, y, group) for each input from the episodes."""
    std = std_vector()
    rows = {"state": [], "policy_input": [], "context": []}
    for group, (states, label) in enumerate(episodes):
        for t in range(SKIP, len(states), EVERY):
            s = states[t]
            rows["state"].append((s, label, group))
            rows["policy_input"].append((s + noise_rng.standard_normal(s.shape) * std, label, group))
        for start in range(SKIP, len(states) - CONTEXT, CONTEXT):
            window = states[start:start + CONTEXT + 1]
            noisy = window + noise_rng.standard_normal(window.shape) * std
            s, s_next = noisy[:-1], noisy[1:]  # the actor's noisy observations, as a context holds them
            summary = np.concatenate([s.mean(0), s.std(0), (s_next - s).mean(0), (s_next - s).std(0)])
            rows["context"].append((summary, label, group))
    return {k: tuple(np.asarray(col) for col in zip(*v)) for k, v in rows.items()}


def probe(X: np.ndarray, y: np.ndarray, groups: np.ndarray) -> float:
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GroupKFold, cross_val_score
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    model = make_pipeline(StandardScaler(), LogisticRegression(max_iter=3000))
    return float(cross_val_score(model, X, y, groups=groups, cv=GroupKFold(5)).mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=6, help="episodes per joint")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
    args = parser.parse_args()
    result = {"episodes_per_joint": args.episodes, "seconds": args.seconds, "seed": args.seed,
              "level": LEVEL, "context_steps": CONTEXT, "experiments": {}}
    for name, (kind, joints) in EXPERIMENTS.items():
        start = time.perf_counter()
        episodes = collect(kind, joints, args.episodes, args.seconds, args.seed)
        inputs = features(episodes, np.random.default_rng(args.seed + 1))
        result["experiments"][name] = {
            "kind": kind, "joints": list(joints), "chance": 1.0 / len(joints),
            "steps_per_episode": [len(s) for s, _ in episodes],
            **{k: round(probe(*v), 3) for k, v in inputs.items()},
            "samples": {k: int(len(v[1])) for k, v in inputs.items()},
            "wall_s": round(time.perf_counter() - start, 1)}
        r = result["experiments"][name]
        print(name, {k: r[k] for k in ("chance", "state", "policy_input", "context")}, flush=True)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "information.json"), "w") as f:
        json.dump(result, f, indent=2)
    lines = ["| experiment | fault | chance | one state | the policy's input | a 50-step context |",
             "|---|---|---|---|---|---|"]
    for name, r in result["experiments"].items():
        lines.append(f"| {name} | {r['kind']} on {len(r['joints'])} joints | {r['chance']:.3f} | "
                     f"{r['state']:.3f} | {r['policy_input']:.3f} | {r['context']:.3f} |")
    with open(os.path.join(args.out, "information.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
