"""Can a context encoder read the injured leg from Algorithm-2 contexts at all, and what does it need?

    .venv/bin/python results/encoder/offline_study.py collect \
        --checkpoint runs/<diagonal run>/checkpoints/last.pt --out runs/study/diag_contexts.npz \
        [--fit-per-task 50] [--test-per-task 25]
    .venv/bin/python results/encoder/offline_study.py train --contexts runs/study/diag_contexts.npz \
        '[{"steps": 1500}, {"steps": 1500, "standardize": true, "delta": true, "kl": 0.01}]'

``collect`` gathers fresh Algorithm-2 contexts (``held_out_contexts``: from standing, reference
leg FL, z = 0, the checkpoint's mean action) of every training task, a fit set and a test set
with disjoint seeds. ``train`` fits a fresh encoder and recognizer (the modules' own cores) on the
fit set by eq. (17)'s cross-entropy alone, plus beta KL, with each batch a random subset of 25-50
transitions of 64 fit contexts, and scores the posterior mean of each test context, as Algorithm
2 reads it. No critic, no RL: it isolates what the encoder's inputs, the KL weight and the number
of distinct contexts do to generalization. One JSON line per setting.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np
import torch

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)

from modules.context_encoder import ContextEncoder, kl_to_standard_normal  # noqa: E402
from modules.recognizer import Recognizer  # noqa: E402
from pipeline.world import keys  # noqa: E402
from pipeline.world.robots import LEGS  # noqa: E402


def collect(args) -> None:
    from pipeline.evaluation.diagnostics import DIAGNOSTIC_SEED, held_out_contexts
    from pipeline.learn.runspec import agent_from_checkpoint

    agent, robot, spec = agent_from_checkpoint(args.checkpoint)
    tasks = list(spec.splits()["train"])
    data = {}
    for name, per, seed in (("fit", args.fit_per_task, DIAGNOSTIC_SEED + 1000),
                            ("test", args.test_per_task, DIAGNOSTIC_SEED + 2000)):
        started = time.time()
        got = held_out_contexts(agent, spec, robot, tasks, per, seed=seed)
        print(name, len(got["task"]), "contexts", round(time.time() - started), "s;",
              "the checkpoint's recognizer", float(np.mean(got["true_leg"] == got["predicted_leg"])),
              flush=True)
        data.update({f"{name}_{k}": v for k, v in got.items()})
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    np.savez_compressed(args.out, **data)


def subset_batch(x: torch.Tensor, rng, batch: int, subset) -> tuple[torch.Tensor, torch.Tensor]:
    """``batch`` contexts drawn from ``x`` [N, steps, D], each cut to one random ``n`` of its
    transitions (n in ``subset``, the same for the batch); returns (contexts, their indices)."""
    b = torch.tensor(rng.integers(0, len(x), batch))
    n = int(rng.integers(subset[0], subset[1] + 1))
    cols = torch.tensor(np.stack([rng.permutation(x.shape[1])[:n] for _ in range(batch)]))
    return torch.gather(x[b], 1, cols[..., None].expand(-1, -1, x.shape[-1])), b


def fit_and_score(data, per_task=None, kl=0.0, standardize=False, delta=False, steps=2000, batch=64,
                  subset=(25, 50), seed=0, latent=5, lr=3e-4) -> dict:
    """Train on the fit contexts (``per_task`` of each task, all if None), score the test ones."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    fit_x, test_x = (torch.tensor(data[f"{s}_context"]).float() for s in ("fit", "test"))
    fit_y, test_y = (torch.tensor([LEGS.index(leg) for leg in data[f"{s}_true_leg"]])
                     for s in ("fit", "test"))
    fit_task = data["fit_task"]
    idx = np.arange(len(fit_y))
    if per_task is not None:
        idx = np.concatenate([np.where(fit_task == t)[0][:per_task] for t in sorted(set(fit_task))])
    x, y, tx = fit_x[idx], fit_y[idx], test_x
    d = keys.STATE_DIM
    if delta:  # s' - s appended, as the normalized_delta encoder does
        x, tx = (torch.cat([c, c[..., -d:] - c[..., :d]], -1) for c in (x, tx))
    flat = x.reshape(-1, x.shape[-1])
    mu, sd = (flat.mean(0), flat.std(0) + 1e-3) if standardize else (0.0, 1.0)
    enc, rec = ContextEncoder(x.shape[-1], latent), Recognizer(latent)
    opt = torch.optim.Adam([*enc.parameters(), *rec.parameters()], lr=lr)
    started = time.time()
    for _ in range(steps):
        ctx, b = subset_batch(x, rng, batch, subset)
        loc, var = enc((ctx - mu) / sd)
        z = loc + var.sqrt() * torch.randn_like(loc)
        loss = torch.nn.functional.cross_entropy(rec(z), y[b]) + kl * kl_to_standard_normal(loc, var).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        train_acc = (rec(enc((x - mu) / sd)[0]).argmax(-1) == y).float().mean().item()
        loc, var = enc((tx - mu) / sd)
        pred = rec(loc).argmax(-1)
        kl_dims = (0.5 * (var + loc ** 2 - 1 - var.log())).mean(0).tolist()
    return {"per_task": per_task, "kl": kl, "standardize": standardize, "delta": delta, "steps": steps,
            "train_acc": round(train_acc, 3), "test_acc": round((pred == test_y).float().mean().item(), 3),
            "per_leg": {leg: round((pred[test_y == k] == k).float().mean().item(), 3)
                        for k, leg in enumerate(LEGS)},
            "kl_per_dim": [round(v, 2) for v in kl_dims], "seconds": round(time.time() - started)}


def recognizer_on_frozen_encoder(data, checkpoint: str, *, start: str = "fresh", steps: int = 1500,
                                 batch: int = 64, subset=(25, 50), seed: int = 0, lr: float = 3e-4) -> dict:
    """Eq. (17) as the paper words it: the recognizer trained on the z of an encoder "which has
    been previously trained" (the checkpoint's, frozen), on the fit contexts; ``start`` fresh
    (a new recognizer) or trained (the checkpoint's own, trained on). Scored on the test set."""
    from pipeline.learn.runspec import agent_from_checkpoint

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    agent, _, _ = agent_from_checkpoint(checkpoint)
    encoder = agent.encoder.requires_grad_(False)
    rec = Recognizer(agent.config.latent_dim, agent.config.recognizer_hidden)
    if start == "trained":
        rec.load_state_dict(agent.recognizer.state_dict())
    x, tx = (torch.tensor(data[f"{s}_context"]).float() for s in ("fit", "test"))
    y, ty = (torch.tensor([LEGS.index(leg) for leg in data[f"{s}_true_leg"]]) for s in ("fit", "test"))
    with torch.no_grad():
        before = (agent.recognizer(encoder(tx)[0]).argmax(-1) == ty).float().mean().item()
    opt = torch.optim.Adam(rec.parameters(), lr=lr)
    started = time.time()
    for _ in range(steps):
        ctx, b = subset_batch(x, rng, batch, subset)
        loc, var = encoder(ctx)
        loss = torch.nn.functional.cross_entropy(rec(loc + var.sqrt() * torch.randn_like(loc)), y[b])
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        pred = rec(encoder(tx)[0]).argmax(-1)
    return {"frozen_encoder": checkpoint, "start": start, "steps": steps,
            "checkpoint_recognizer": round(before, 3),
            "test_acc": round((pred == ty).float().mean().item(), 3),
            "per_leg": {leg: round((pred[ty == k] == k).float().mean().item(), 3)
                        for k, leg in enumerate(LEGS)},
            "seconds": round(time.time() - started)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser("collect")
    c.add_argument("--checkpoint", required=True)
    c.add_argument("--out", required=True)
    c.add_argument("--fit-per-task", type=int, default=50)
    c.add_argument("--test-per-task", type=int, default=25)
    t = sub.add_parser("train")
    t.add_argument("--contexts", required=True)
    t.add_argument("settings", help="a JSON list of fit_and_score keyword sets")
    r = sub.add_parser("recognizer", help="a recognizer on a checkpoint's frozen encoder")
    r.add_argument("--contexts", required=True)
    r.add_argument("--checkpoint", required=True)
    r.add_argument("settings", help="a JSON list of recognizer_on_frozen_encoder keyword sets")
    args = parser.parse_args()
    if args.command == "collect":
        collect(args)
        return
    torch.set_num_threads(2)
    data = dict(np.load(args.contexts))
    for setting in json.loads(args.settings):
        if args.command == "recognizer":
            print(json.dumps(recognizer_on_frozen_encoder(data, args.checkpoint, **setting)), flush=True)
        else:
            print(json.dumps(fit_and_score(data, **setting)), flush=True)


if __name__ == "__main__":
    main()
