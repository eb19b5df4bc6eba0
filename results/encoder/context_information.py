"""How much of the fault is in an Algorithm-2 context at all? An upper bound for the encoder.

    .venv/bin/python results/encoder/context_information.py --checkpoint runs/<run>/checkpoints/last.pt \
        [--per-task 100] [--out results/encoder/context_information.json]

Collects fresh Algorithm-2 contexts (pipeline.evaluation.diagnostics.held_out_contexts: from
standing, reference leg FL, z = 0, the checkpoint's mean action, ``adapt_steps`` steps) for every
training task of the checkpoint's experiment, twice with disjoint seeds. A standardized logistic
regression on hand summaries of each context (per joint: the mean absolute change of the angle
between s and s', the mean and spread of the angle and velocity; the body's mean velocities,
roll/pitch and contacts; the mean reward) is fitted on the first set and scored on the second.
If it reads the injured leg far better than the recognizer does, the information is in the
context and the encoder's training is what loses it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)

from pipeline.evaluation.diagnostics import DIAGNOSTIC_SEED, held_out_contexts  # noqa: E402
from pipeline.learn.runspec import agent_from_checkpoint  # noqa: E402
from pipeline.world import keys  # noqa: E402


def summaries(context: np.ndarray) -> np.ndarray:
    """[contexts, steps, transition] -> [contexts, features] (see the module docstring)."""
    d = keys.STATE_DIM
    s, s_next, reward = context[..., :d], context[..., -d:], context[..., d + 12]
    offsets, i = {}, 0
    for key, width in keys.STATE_LAYOUT:
        offsets[key] = slice(i, i + width)
        i += width
    q, q_next = s[..., offsets[keys.JOINT_POS]], s_next[..., offsets[keys.JOINT_POS]]
    dq = s[..., offsets[keys.JOINT_VEL]]
    parts = [np.abs(q_next - q).mean(1), q.mean(1), q.std(1), dq.mean(1), np.abs(dq).mean(1),
             s[..., offsets[keys.BASE_LIN_VEL]].mean(1), s[..., offsets[keys.BASE_RPY]].mean(1),
             s[..., offsets[keys.BASE_ANG_VEL]].mean(1), s[..., offsets[keys.FOOT_CONTACT]].mean(1),
             reward.mean(1, keepdims=True)]
    return np.concatenate(parts, 1)


def main() -> None:
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    parser = argparse.ArgumentParser()
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--per-task", type=int, default=100)
    parser.add_argument("--out", default=os.path.join(ROOT, "results", "encoder", "context_information.json"))
    args = parser.parse_args()
    agent, robot, spec = agent_from_checkpoint(args.checkpoint)
    tasks = list(spec.splits()["train"])
    fit = held_out_contexts(agent, spec, robot, tasks, args.per_task, seed=DIAGNOSTIC_SEED + 1000)
    test = held_out_contexts(agent, spec, robot, tasks, args.per_task, seed=DIAGNOSTIC_SEED + 2000)
    out = {"checkpoint": args.checkpoint, "tasks": tasks, "per_task": args.per_task,
           "recognizer_accuracy": float(np.mean(test["true_leg"] == test["predicted_leg"]))}
    for label in ("true_leg", "task"):
        model = make_pipeline(StandardScaler(), LogisticRegression(max_iter=5000, C=1.0))
        model.fit(summaries(fit["context"]), fit[label])
        predicted = model.predict(summaries(test["context"]))
        per_class = {c: float(np.mean(predicted[test[label] == c] == c)) for c in np.unique(test[label])}
        out[f"summary_probe_{label}"] = {"accuracy": float(np.mean(predicted == test[label])),
                                         "per_class": per_class}
        zmodel = make_pipeline(StandardScaler(), LogisticRegression(max_iter=5000))
        zmodel.fit(fit["z"], fit[label])
        out[f"z_probe_{label}"] = float(np.mean(zmodel.predict(test["z"]) == test[label]))
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=2)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
