"""The information bound: how well can the fault be read from one state, from the policy's own
input, and from an Algorithm-2 context, on the forward stuck experiment and on a hidden one?

    python results/hidden/information.py [--episodes 6] [--seconds 10] [--out results/hidden]

For each experiment, Ref-Only episodes (the RAG with a zero residual, reference leg FL) with one
faulty joint each, its value drawn from the kind's training range at the curriculum's widest level
(level 4), on the 2-core machine in one batched env per experiment:

* ``forward``: the paper's stuck joints on the four training joints (FL/FR hip, knee);
* ``offset``: an encoder offset on each of the 12 joints (``pipeline/world/faults/offset.py``);
* ``offset_front``: an offset of 0.1-0.25 rad, either sign, on the four training joints;
* ``mixed_front``: the four training joints, each weak (level 4's fractions), free or offset by
  0.1-0.25 rad: twelve classes, joint and kind;
* ``hidden``: ``--experiment hidden``'s twelve training tasks (``pipeline/learn/experiments/
  hidden.py``), each episode at one of its validation or test cases, the faults it is judged on.

Four inputs, each labelled with the episode's class (its faulty joint, and its kind where several):

* ``state``: one clean 37-dim state, every 10th step after the first second;
* ``policy_input``: the same state with Table III's noise, what a memoryless actor reads;
* ``context``: 50 consecutive transitions (s, a, r, s') summarised by the mean and standard
  deviation of s and of s' - s (an Algorithm-2 context's length; a Ref-Only a and r add nothing);
* ``context_cov``: the same plus the correlations between the joint angles, the base's roll,
  pitch and yaw and the foot contacts over the window: the gait's phase relations, which a
  product-of-Gaussians encoder over single transitions could only learn indirectly.

Two probes (``pipeline/evaluation/fault_probe.py``), each scored by 5-fold cross-validation with
the folds grouped by episode (no episode is in both the training and the scoring folds): a
standardized logistic regression, and a histogram gradient-boosted tree ensemble (the nonlinear
probe); an input's accuracy is the better of the two. Writes ``information.json`` (accuracy per
experiment and input, beside chance, with each probe's score) and ``information.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from pipeline.evaluation.episodes import run_episodes
from pipeline.evaluation.fault_probe import context_summary, correlations, grouped_probe
from pipeline.learn.experiments import get_experiment
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import FORWARD_TRAIN, Fault, case_fault, task_fault
from pipeline.world.noise import std_vector
from pipeline.world.robots import JOINT_NAMES, make_robot

LEVEL = 4
OFFSET_MAGNITUDE = (0.1, 0.25)
"""|offset| of the narrowed candidates (rad): below 0.1 the body barely shows it."""


def _level(kind: str):
    return lambda joint, rng: task_fault(joint, LEVEL, rng, kind)


def _offset_away_from_zero(joint: str, rng: np.random.Generator) -> Fault:
    value = float(rng.choice((-1.0, 1.0)) * rng.uniform(*OFFSET_MAGNITUDE))
    return Fault((joint,), (value,), ("offset",))


def _classes(kinds: dict, joints) -> list:
    return [(f"{joint}@{kind}", joint, draw) for kind, draw in kinds.items() for joint in joints]


def _registered(name: str) -> list:
    """An experiment of the registry, its training tasks as the classes, each episode's fault at one
    of its held-out cases (validation and test values, drawn at random): the faults it is judged on."""
    exp = get_experiment(name)
    tables = {**exp.cases()["test"], **exp.validation()["cases"]}

    def draw(task: str, rng: np.random.Generator) -> Fault:
        return case_fault(task, str(rng.choice(sorted(tables))), tables)
    return [(task, task, draw) for task in exp.splits["train"]]


EXPERIMENTS = {
    "forward": _classes({"stuck": _level("stuck")}, FORWARD_TRAIN),
    "offset": _classes({"offset": _level("offset")}, JOINT_NAMES),
    "offset_front": _classes({"offset": _offset_away_from_zero}, FORWARD_TRAIN),
    "mixed_front": _classes({"weak": _level("weak"), "free": _level("free"),
                             "offset": _offset_away_from_zero}, FORWARD_TRAIN),
    "hidden": _registered("hidden"),
}
"""Experiment -> its classes: (label, task, draw(task, rng) -> the episode's Fault)."""
DEFAULT_EXPERIMENTS = ("forward", "hidden", "offset_front", "mixed_front")
CONTEXT = 50
SKIP = 50
"""Steps left out at the start (the first second: the gait starts from standing)."""
EVERY = 10


def _states(data: dict) -> np.ndarray:
    return np.concatenate([data[k] for k in ("base_lin_vel", "base_rpy", "base_ang_vel", "q", "dq",
                                             "foot_contact")], 1)


def collect(classes, episodes: int, seconds: float, seed: int):
    """Per episode: (its clean states [steps, 37], the label)."""
    rng = np.random.default_rng(seed)
    faults, labels = [], []
    for label, (_, task, draw) in enumerate(classes):
        for _ in range(episodes):
            faults.append(draw(task, rng))
            labels.append(label)
    out = run_episodes(make_robot("a1"), faults, EnvConfig(episode_seconds=seconds), seed=seed)
    return [(_states(d), lab) for (d, _), lab in zip(out, labels)]


PHASE_COLUMNS = np.r_[3:6, 9:21, 33:37]
"""The state's roll, pitch, yaw, the 12 joint angles and the 4 foot contacts (``_states``'s order)."""


def features(episodes, noise_rng: np.random.Generator):
    """(X, y, group) for each input from the episodes."""
    std = std_vector()
    rows = {"state": [], "policy_input": [], "context": [], "context_cov": []}
    for group, (states, label) in enumerate(episodes):
        for t in range(SKIP, len(states), EVERY):
            s = states[t]
            rows["state"].append((s, label, group))
            rows["policy_input"].append((s + noise_rng.standard_normal(s.shape) * std, label, group))
        for start in range(SKIP, len(states) - CONTEXT, CONTEXT):
            window = states[start:start + CONTEXT + 1]
            noisy = window + noise_rng.standard_normal(window.shape) * std
            summary = context_summary(noisy)  # the actor's noisy observations, as a context holds them
            rows["context"].append((summary, label, group))
            rows["context_cov"].append((np.concatenate([summary, correlations(noisy[:-1, PHASE_COLUMNS])]),
                                        label, group))
    return {k: tuple(np.asarray(col) for col in zip(*v)) for k, v in rows.items()}


INPUTS = ("state", "policy_input", "context", "context_cov")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=6, help="episodes per class")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--experiments", default=",".join(DEFAULT_EXPERIMENTS),
                        help=f"comma-separated, of: {', '.join(EXPERIMENTS)}")
    parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
    args = parser.parse_args()
    names = [n for n in args.experiments.split(",") if n]
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown or not names:
        parser.exit(2, f"error: unknown experiment {', '.join(unknown) or '(none)'}; valid choices: "
                       f"{', '.join(EXPERIMENTS)}\n")
    result = {"episodes_per_joint": args.episodes, "seconds": args.seconds, "seed": args.seed,
              "level": LEVEL, "context_steps": CONTEXT, "experiments": {}}
    for name in names:
        classes = EXPERIMENTS[name]
        start = time.perf_counter()
        episodes = collect(classes, args.episodes, args.seconds, args.seed)
        inputs = features(episodes, np.random.default_rng(args.seed + 1))
        scores = {k: grouped_probe(*v) for k, v in inputs.items()}
        result["experiments"][name] = {
            "classes": [label for label, _, _ in classes], "chance": round(1.0 / len(classes), 4),
            **{k: v["best"] for k, v in scores.items()}, "probes": scores,
            "steps_per_episode": [len(s) for s, _ in episodes],
            "samples": {k: int(len(v[1])) for k, v in inputs.items()},
            "wall_s": round(time.perf_counter() - start, 1)}
        r = result["experiments"][name]
        print(name, {k: r[k] for k in ("chance", *INPUTS)}, flush=True)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "information.json"), "w") as f:
        json.dump(result, f, indent=2)
    lines = ["| experiment | classes | chance | one state | the policy's input | a 50-step context | "
             "the context with correlations |", "|---|---|---|---|---|---|---|"]
    for name, r in result["experiments"].items():
        lines.append(f"| {name} | {len(r['classes'])} | {r['chance']:.3f} | "
                     + " | ".join(f"{r[k]:.3f}" for k in INPUTS) + " |")
    with open(os.path.join(args.out, "information.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
