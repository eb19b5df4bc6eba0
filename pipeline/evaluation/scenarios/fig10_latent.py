"""Fig. 10: the latent space of the diagonal model. 1,200 held-out contexts (100 per stuck
joint, angles drawn uniformly from the curriculum's widest level, fresh simulator and noise
seeds: none of them is in the training buffers), each the first ``adapt_steps`` steps of
Algorithm 2 with reference leg FL; z is the posterior mean of each context. (a) a t-SNE
(scikit-learn) of the 1,200 z, coloured by injured leg, marked by joint kind; (b) the
recognizer's confusion matrix on the same 1,200 (the paper: 1 of 1,200 misclassified).

Beside the picture, how well z itself tells the joints apart: the 5-fold cross-validated
accuracy of a 5-nearest-neighbour classifier on z, per joint kind (the paper reads its
t-SNE as separating hips and knees but mixing the abduction joints)."""

from __future__ import annotations

import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from sklearn.manifold import TSNE  # noqa: E402
from sklearn.model_selection import cross_val_predict  # noqa: E402
from sklearn.neighbors import KNeighborsClassifier  # noqa: E402

from pipeline.evaluation.diagnostics import held_out_contexts  # noqa: E402
from pipeline.evaluation.scenarios.common import checkpoint_path  # noqa: E402
from pipeline.evaluation.scenarios.runs import DIAGONAL  # noqa: E402
from pipeline.learn.runspec import agent_from_checkpoint  # noqa: E402
from pipeline.world.faults import NUM_LEVELS, joint_kind  # noqa: E402
from pipeline.world.robots import JOINT_NAMES, LEGS  # noqa: E402

RUNS = {"meta_sac": DIAGONAL}
PER_JOINT = 100
SMOKE_PER_JOINT = 10
"""A smoke run's figure reads 120 contexts: building 1,200 simulators takes minutes."""
CONTEXT_SEED = 10_000
"""Seeds of the contexts' angles, simulators and noise: far from every training seed."""
MARKERS = {"ab": "o", "hip": "^", "knee": "s"}


def latent_contexts(run_dir: str, per_joint: int = PER_JOINT, seed: int = CONTEXT_SEED) -> dict:
    """z (posterior mean), stuck joint, true and predicted injured leg of ``per_joint``
    adaptations per joint; one batched episode of ``adapt_steps`` steps per joint (the
    diagnostics' ``held_out_contexts``, at this figure's own seeds)."""
    agent, robot, spec = agent_from_checkpoint(checkpoint_path(run_dir))
    data = held_out_contexts(agent, spec, robot, JOINT_NAMES, per_joint, seed=seed)
    return {"z": data["z"], "joint": data["task"], "true_leg": data["true_leg"],
            "predicted_leg": data["predicted_leg"]}


def knn_accuracy(z: np.ndarray, joints: np.ndarray) -> dict:
    """5-fold cross-validated 5-NN accuracy of the stuck joint from z: overall and per joint kind."""
    pred = cross_val_predict(KNeighborsClassifier(5), z, joints, cv=5)
    kinds = np.array([joint_kind(j) for j in joints])
    out = {"all": float(np.mean(pred == joints))}
    out.update({k: float(np.mean(pred[kinds == k] == joints[kinds == k])) for k in MARKERS})
    return out


def draw(run_dirs: dict[str, str], out_dir: str) -> dict:
    """Writes ``fig10_latent.png`` and ``fig10.json``."""
    with open(os.path.join(run_dirs["meta_sac"], "config.json")) as f:
        per_joint = SMOKE_PER_JOINT if json.load(f)["preset"] == "smoke" else PER_JOINT
    data = latent_contexts(run_dirs["meta_sac"], per_joint)
    n = len(data["z"])
    embedded = TSNE(n_components=2, perplexity=30, init="pca", random_state=0).fit_transform(data["z"])
    confusion = np.zeros((len(LEGS), len(LEGS)), dtype=int)
    for t, p in zip(data["true_leg"], data["predicted_leg"]):
        confusion[LEGS.index(t), LEGS.index(p)] += 1
    wrong = int(n - np.trace(confusion))

    fig, (ax, cm) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1.4, 1]})
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for joint in JOINT_NAMES:
        sel = data["joint"] == joint
        leg, kind = joint.split("_")
        ax.scatter(embedded[sel, 0], embedded[sel, 1], s=9, marker=MARKERS[kind], label=joint,
                   color=colours[LEGS.index(leg)], alpha=0.7 if kind != "ab" else 0.45)
    ax.set_xlabel("t-SNE dimension 1 (a.u.)")
    ax.set_ylabel("t-SNE dimension 2 (a.u.)")
    ax.set_title(f"(a) t-SNE of z from {n} held-out contexts (colour: leg, marker: joint)", fontsize=10)
    ax.legend(ncol=4, fontsize=7, markerscale=1.5)
    cm.imshow(confusion, cmap="Blues")
    for i in range(len(LEGS)):
        for j in range(len(LEGS)):
            cm.text(j, i, str(confusion[i, j]), ha="center", va="center",
                    color="white" if confusion[i, j] > confusion.max() / 2 else "black")
    cm.set_xticks(range(len(LEGS)), LEGS)
    cm.set_yticks(range(len(LEGS)), LEGS)
    cm.set_xlabel("predicted injured leg")
    cm.set_ylabel("true injured leg")
    cm.set_title(f"(b) recognizer: {wrong} of {n} misclassified ({100 * (1 - wrong / n):.1f} % right)",
                 fontsize=10)
    fig.tight_layout()
    os.makedirs(out_dir, exist_ok=True)
    fig.savefig(os.path.join(out_dir, "fig10_latent.png"), dpi=120)
    plt.close(fig)

    knn = knn_accuracy(data["z"], data["joint"])
    summary = {"run": os.path.basename(run_dirs["meta_sac"]), "contexts": n, "per_joint": per_joint,
               "angles": f"uniform over curriculum level {NUM_LEVELS - 1}", "context_seed": CONTEXT_SEED,
               "legs": list(LEGS), "confusion": confusion.tolist(), "misclassified": wrong,
               "recognizer_accuracy": float(np.trace(confusion) / n),
               "recognizer_accuracy_by_leg": {leg: float(confusion[i, i] / confusion[i].sum())
                                              for i, leg in enumerate(LEGS)},
               "joint_from_z_knn_accuracy": knn}
    summary["headline"] = (f"recognizer {wrong}/{n} misclassified; 5-NN joint accuracy from z: "
                           + ", ".join(f"{k} {v:.2f}" for k, v in knn.items()))
    with open(os.path.join(out_dir, "fig10.json"), "w") as f:
        json.dump(summary, f, indent=2)
    return summary
