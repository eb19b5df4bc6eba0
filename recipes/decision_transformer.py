"""DT: per-task experts, an offline dataset and a Decision Transformer (section IV-C, ref. [17]).

    python recipes/decision_transformer.py [--preset smoke|quick|paper] [--any-field VALUE ...]

Bill of materials: config -> experts (``meta_sac.py`` restricted to one training task each:
SAC on the RAG residual, z = 0, reference leg FL; trained once into ``--experts-dir`` and
shared by every DT seed) -> dataset (expert episodes at the curriculum's angles with
returns-to-go, a TorchRL buffer on disk, shared too) -> the DT (TorchRL's ``DTActor``, a GPT-2
built from a config) -> ``DTLoss`` -> AdamW with a linear warm-up -> the loop (contexts of K
steps of one episode) -> evaluation on every train and test task with a rolling context of
the DT's own last K steps, reference leg FL (no recognizer). The DT never sees a test task.
"""

from __future__ import annotations

import dataclasses
import fcntl
import json
import os
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch
from torchrl.objectives import DTLoss
from tqdm import tqdm

from modules.decision_transformer import make_dt_module
from pipeline.cli import parse_config, run_recipe
from pipeline.evaluation.evaluate import evaluate
from pipeline.evaluation.expert_episodes import expert_episodes
from pipeline.evaluation.methods import Method, register
from pipeline.evaluation.run_report import finish_run
from pipeline.learn import dt_dataset
from pipeline.learn.checkpoint import load_checkpoint, rng_state, save_checkpoint, set_rng_state
from pipeline.learn.collection import COLLECTORS
from pipeline.learn.dt_controller import DT_FORMAT, DTController, dt_policy
from pipeline.learn.run_log import MetricLog, RunClock
from pipeline.learn.run_setup import (
    TrainConfig,
    learner_threads,
    open_run_dir,
    run_name,
)
from pipeline.learn.runspec import RunSpec
from pipeline.learn.tasks import training_tasks
from pipeline.learn.validation import (
    FRACTION,
    LOGGERS,
    NON_NEGATIVE,
    POSITIVE,
    check_choices,
    check_numbers,
    ranged,
)
from pipeline.world import keys
from pipeline.world.robots import make_robot
from recipes import meta_sac

TARGET_RETURNS = ("max", "p90")


@dataclass
class Config(TrainConfig):
    """Every field can be set on the command line; ``--preset`` picks the defaults."""

    checkpoint_format: ClassVar[str] = DT_FORMAT

    preset: str = "quick"
    """smoke (seconds, for tests), quick, paper (the experts at meta-SAC's paper preset)."""
    recipe: str = "decision_transformer"
    method: str = "DT"
    experiment: str = "forward"
    """The experts train on this experiment's training tasks; the DT is tested on all."""
    seed: int = ranged(0, NON_NEGATIVE)
    """The DT's seed (its initial weights and context sampling)."""
    expert_frames: int = ranged(80_000, POSITIVE)
    """Environment frames per expert (one robot on one task). 40k (a quarter of meta-SAC's
    quick budget, the same frames per task) left the experts' own-task MELV at 0.11-0.69 with
    no upward trend and the FL_hip expert below Ref-Only, so the experts get twice that."""
    expert_seed: int = ranged(0, NON_NEGATIVE)
    """The experts' and the dataset's seed, shared by every DT seed."""
    experts_dir: str = "runs/dt-experts"
    """Where the experts and the dataset live (made once, reused by later runs)."""
    episodes_per_task: int = ranged(25, POSITIVE)
    """Dataset episodes per expert, the stuck angle drawn from curriculum level 0, 1, .., 4 in turn."""
    context: int = ranged(20, POSITIVE)
    """K: steps in the DT's context."""
    embed: int = ranged(128, POSITIVE)
    layers: int = ranged(3, POSITIVE)
    heads: int = ranged(1, POSITIVE)
    dropout: float = ranged(0.1, FRACTION)
    batch_size: int = ranged(64, POSITIVE)
    """Contexts per gradient step."""
    updates: int = ranged(10_000, POSITIVE)
    """Gradient steps on the dataset."""
    lr: float = ranged(1e-4, POSITIVE)
    weight_decay: float = ranged(1e-4, NON_NEGATIVE)
    warmup_updates: int = ranged(1_000, POSITIVE)
    """Linear learning-rate warm-up, as in the DT paper."""
    grad_clip: float = ranged(0.25, POSITIVE)
    return_scale: float = ranged(100.0, POSITIVE)
    """Returns-to-go enter the model divided by this (an episode of 500 steps returns 0-400)."""
    target_return: str = "max"
    """The return the DT is asked for at test time: max (the dataset's highest episode
    return) or p90 (its 90th percentile)."""
    checkpoint_every: int = ranged(1_000, POSITIVE)
    """Gradient steps between checkpoints (and at the end)."""
    collector: str = "multiprocess"
    """The experts' collector (``meta_sac.py``'s field); the DT itself trains offline."""


METHOD = register(Method.of(Config, color="C7", order=7))


PRESETS = {
    "smoke": dict(expert_frames=480, episodes_per_task=2, episode_seconds=1.0, context=5, embed=16, layers=1,
                  batch_size=4, updates=20, warmup_updates=5, eval_seeds=(0,), eval_seconds=1.0,
                  checkpoint_every=10, logger="none"),
    "quick": {},
    "paper": dict(expert_frames=500_000, updates=100_000, embed=256, layers=4, heads=4, warmup_updates=10_000,
                  checkpoint_every=5_000),
}


def parse(argv: list[str] | None = None, config_class: type = Config) -> Config:
    return parse_config(config_class, PRESETS, argv)


def validate(cfg: Config) -> None:
    check_numbers(cfg)
    check_choices(cfg, {"experiment": ("forward",), "target_return": TARGET_RETURNS,
                        "logger": LOGGERS, "collector": COLLECTORS})
    make_robot(cfg.robot, cfg.urdf)


def train_experts(cfg: Config) -> dict[str, str]:
    """One meta_sac.py run per training task (skipped when finished, resumed when killed)."""
    dirs = {}
    for task in training_tasks(cfg.experiment, "train"):
        name = f"{cfg.robot}__dt_expert__{task}__{cfg.preset}__seed{cfg.expert_seed}"
        run_dir = dirs[task] = os.path.join(cfg.experts_dir, name)
        last = os.path.join(run_dir, "checkpoints", "last.pt")
        if os.path.isfile(os.path.join(run_dir, "results.json")) and os.path.isfile(last):
            continue
        argv = ["--preset", cfg.preset, "--recipe", "dt_expert",
                "--method", f"Expert {task}", "--no-use-context", "--train-tasks", task,
                "--experiment", cfg.experiment, "--total-frames", str(cfg.expert_frames),
                "--seed", str(cfg.expert_seed), "--robot", cfg.robot, "--runs-dir", cfg.experts_dir,
                "--run-name", name, "--logger", cfg.logger, "--residual-bound", str(cfg.residual_bound),
                "--eval-seeds", *map(str, cfg.eval_seeds), "--eval-seconds", str(cfg.eval_seconds),
                "--collector", cfg.collector if cfg.preset != "smoke" else "sync"]
        argv += ["--urdf", cfg.urdf] if cfg.urdf else []
        argv += ["--resume", last] if os.path.isfile(last) else []
        print(f"training the {task} expert ({cfg.expert_frames} frames) into {run_dir}")
        meta_sac.main(meta_sac.parse(argv))
    return dirs


def expert_scores(run_dir: str, task: str) -> dict:
    """The expert's own MELV and MERP on its task (both cases, its evaluation seeds)."""
    with open(os.path.join(run_dir, "results.json")) as f:
        records = [r for r in json.load(f)["records"] if r["task"] == task and r["method"] != "Ref-Only"]
    return {m: float(np.mean([r[m] for r in records])) for m in ("MELV", "MERP")}


def make_dataset(cfg: Config, experts: dict[str, str]):
    """The shared dataset (collected once): (buffer, manifest)."""
    kind = "" if cfg.fault_kind == "stuck" else f"__{cfg.fault_kind}"  # stuck: the names of before
    directory = os.path.join(cfg.experts_dir, f"dataset__{cfg.robot}__{cfg.preset}__seed{cfg.expert_seed}"
                                              f"__{cfg.episodes_per_task}ep{kind}")
    if not os.path.isfile(os.path.join(directory, dt_dataset.MANIFEST)):
        spec = RunSpec({**dataclasses.asdict(cfg), "eval_seconds": cfg.episode_seconds})
        started, episodes, per_task = time.perf_counter(), [], {}
        for i, (task, run_dir) in enumerate(tqdm(experts.items(), desc="dataset (experts)")):
            pieces, returns = expert_episodes(
                os.path.join(run_dir, "checkpoints", "last.pt"), task, episodes=cfg.episodes_per_task,
                config=spec.eval_env_config(), seed=1_000 * cfg.expert_seed + i, kind=cfg.fault_kind)
            for piece in pieces:
                piece.set(keys.TASK_ID, torch.full((piece.shape[0], 1), i, dtype=torch.int64))
            episodes += pieces
            scores = {f"expert_{k}": v for k, v in expert_scores(run_dir, task).items()}
            per_task[task] = {"run": run_dir, "checkpoint": os.path.join(run_dir, "checkpoints", "last.pt"),
                              "episodes": len(pieces), "frames": int(sum(p.shape[0] for p in pieces)),
                              "returns": returns, **scores}
        buffer = dt_dataset.build_dataset(episodes, context=cfg.context, batch_size=cfg.batch_size)
        returns = [r for t in per_task.values() for r in t["returns"]]
        manifest = {"experts": per_task, "episodes": len(episodes), "frames": len(buffer),
                    "episodes_per_task": cfg.episodes_per_task, "episode_seconds": cfg.episode_seconds,
                    "expert_frames": cfg.expert_frames, "expert_seed": cfg.expert_seed,
                    "return_max": max(returns), "return_p90": float(np.percentile(returns, 90)),
                    "collection_s": round(time.perf_counter() - started, 1)}
        dt_dataset.save_dataset(buffer, directory, manifest)
    buffer, manifest = dt_dataset.load_dataset(directory, context=cfg.context, batch_size=cfg.batch_size)
    return buffer, {**manifest, "path": directory}


def main(cfg: Config) -> dict:
    validate(cfg)
    state = load_checkpoint(cfg.resume, expected=Config.checkpoint_format) if cfg.resume else None
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    torch.set_num_threads(learner_threads(cfg.torch_threads))
    robot = make_robot(cfg.robot, cfg.urdf)
    name = run_name(cfg, robot.name, state)

    # Experts and the dataset (shared by every DT seed: a lock keeps two DT runs started
    # together, as pipeline.compare --parallel does, from training the same experts twice).
    os.makedirs(cfg.experts_dir, exist_ok=True)
    with open(os.path.join(cfg.experts_dir, ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        experts = train_experts(cfg)
        buffer, manifest = make_dataset(cfg, experts)
    run_dir = open_run_dir(cfg, name)

    # The DT, its loss and optimizer.
    policy = dt_policy(dataclasses.asdict(cfg))
    observations = buffer[:][keys.OBSERVATION_ACTOR]
    policy.set_normalizer(observations.mean(0), observations.std(0))
    loss = DTLoss(make_dt_module(policy), loss_function="l2")
    loss.set_keys(action_pred=keys.ACTION_PRED, action_target=keys.ACTION)
    optimizer = torch.optim.AdamW(loss.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    schedule = torch.optim.lr_scheduler.LambdaLR(optimizer,
                                                 lambda step: min(1.0, (step + 1) / cfg.warmup_updates))
    target = float(manifest[f"return_{cfg.target_return}"])

    log, timer = MetricLog(cfg.logger, run_dir, name, dataclasses.asdict(cfg)), RunClock()
    updates = 0
    if state is not None:
        policy.load_state_dict(state["policy"])
        optimizer.load_state_dict(state["optimizer"])
        schedule.load_state_dict(state["schedule"])
        updates = state["updates"]
        set_rng_state(state["rng"])
        timer = RunClock(state["timer"])
    last_path = os.path.join(run_dir, "checkpoints", "last.pt")

    def checkpoint() -> None:
        save_checkpoint(last_path, {"config": dataclasses.asdict(cfg), "policy": policy.state_dict(),
                                    "optimizer": optimizer.state_dict(), "schedule": schedule.state_dict(),
                                    "updates": updates, "target_return": target, "rng": rng_state(),
                                    "timer": dict(timer.totals), "run_name": name},
                    format=Config.checkpoint_format)

    policy.train()
    bar = tqdm(total=cfg.updates, initial=updates, desc="DT updates", dynamic_ncols=True)
    started, first_loss = time.perf_counter(), None
    while updates < cfg.updates:
        batch = dt_dataset.sample_contexts(buffer, cfg.batch_size, cfg.context)
        value = loss(batch)["loss"]
        optimizer.zero_grad()
        value.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), cfg.grad_clip)
        optimizer.step()
        schedule.step()
        updates += 1
        first_loss = first_loss if first_loss is not None else float(value.detach())
        bar.update(1)
        if updates % 50 == 0 or updates == cfg.updates:
            action_loss = float(value.detach())
            log.log({"train/loss_action": action_loss, "train/lr": schedule.get_last_lr()[0]}, updates)
            bar.set_postfix(loss=f"{action_loss:.4f}")
        if updates % cfg.checkpoint_every == 0 or updates == cfg.updates:
            timer.add("train", time.perf_counter() - started)
            started = time.perf_counter()
            checkpoint()
    bar.close()
    log.write_csv(os.path.join(run_dir, "metrics.csv"))

    # Evaluation: every train and test task at Fig. 3's two cases, Ref-Only vs the DT.
    policy.eval()
    spec = RunSpec(dataclasses.asdict(cfg))
    def controller(true_legs):
        return DTController(policy, target_return=target, context=cfg.context)

    with timer("evaluate"):
        results = evaluate(None, robot, **spec.evaluation(), seeds=cfg.eval_seeds, method=cfg.method,
                           residual=cfg.residual,
                           residual_bound=cfg.residual_bound, controller=controller)
    results.update({"run": name, "updates": updates, "target_return": target, "frames": 0,
                    "dataset": {k: v for k, v in manifest.items() if k != "experts"},
                    "experts": {t: {k: v for k, v in e.items() if k != "returns"}
                                for t, e in manifest["experts"].items()},
                    "wall_s": {k: round(v, 1) for k, v in timer.totals.items()}})
    finish_run(results, run_dir, robot.name, name, log)
    return {"run_dir": run_dir, "updates": updates, "first_loss": first_loss, "results": results,
            "dataset": manifest["path"]}


def cli(config_class: type = Config) -> None:
    run_recipe(main, config_class, PRESETS, __doc__)


if __name__ == "__main__":
    cli()
