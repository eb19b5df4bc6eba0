"""GrBAL: a dynamics model meta-trained to adapt in one gradient step, with MPC (section IV-C, ref. [11]).

    python recipes/grbal.py [--preset smoke|quick|paper] [--any-field VALUE ...]

Bill of materials (shared by fadm.py and rebal.py, which differ in a few config lines):
config -> env (the four forward training tasks, one robot each, angles from the curriculum
level of the round) -> learner (``pipeline.learn.mbrl.learners``: the dynamics model and how
it adapts to the last M transitions) -> MPC controller (TorchRL's ``CEMPlanner`` over the
adapted model; random shooting when ``plan_iterations=1, top_k=1``) -> transition store
(windows of M + K steps, TorchRL ``SliceSampler``) -> Adam -> one loop: collect an episode per
robot with the current model (the first round with random residuals), fit the model, checkpoint
-> evaluation on every train and test task, reference leg FL (no recognizer), the planner
reading only the robot's own observations.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch
from tensordict import TensorDict
from tqdm import tqdm

from pipeline.cli import parse_config, run_recipe
from pipeline.evaluation.episodes import run_episodes
from pipeline.evaluation.evaluate import evaluate
from pipeline.evaluation.methods import Method, register
from pipeline.evaluation.run_report import finish_run
from pipeline.learn.checkpoint import load_checkpoint, rng_state, save_checkpoint, set_rng_state
from pipeline.learn.mbrl.learners import LEARNERS
from pipeline.learn.mbrl.runs import (
    MBRL_FORMAT,
    add_episodes,
    learner_from_config,
    make_controller,
    make_store,
    windows,
)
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
    LOGGERS,
    NON_NEGATIVE,
    POSITIVE,
    ConfigError,
    check_choices,
    check_numbers,
    ranged,
)
from pipeline.world.env_config import EnvConfig
from pipeline.world.faults import level_for_progress, task_fault
from pipeline.world.robots import make_robot


@dataclass
class Config(TrainConfig):
    """Every field can be set on the command line; ``--preset`` picks the defaults."""

    checkpoint_format: ClassVar[str] = MBRL_FORMAT

    preset: str = "quick"
    """smoke (seconds, for tests), quick (this CPU: a smaller model and planner), paper (the
    sizes of GrBAL's code)."""
    recipe: str = "grbal"
    method: str = "GrBAL"
    learner: str = "grbal"
    """fadm, grbal or rebal: what the model is and how it adapts (``pipeline.learn.mbrl.learners``)."""
    experiment: str = "forward"
    """Trained on its four training tasks; tested on all eight."""
    episode_seconds: float = ranged(10.0, POSITIVE)
    """Length of a collection episode (one per robot per round)."""
    rounds: int = ranged(20, POSITIVE)
    """Collect-then-fit rounds; frames = rounds x 4 robots x up to 500 steps (40k at most)."""
    fit_updates: int = ranged(200, POSITIVE)
    """Gradient steps on the model after each round's collection."""
    batch_size: int = ranged(32, POSITIVE)
    """Windows per gradient step."""
    history: int = ranged(16, POSITIVE)
    """M: the recent transitions the model adapts to (GrBAL's code: 16)."""
    future: int = ranged(16, POSITIVE)
    """K: the transitions after them that the adapted model must predict."""
    hidden: tuple[int, ...] = ranged((256, 256), POSITIVE)
    """The dynamics MLP (GrBAL's code: 512 x 512, the paper preset)."""
    members: int = ranged(1, POSITIVE)
    """Ensemble size (FADM: 5)."""
    inner_lr: float = ranged(0.01, POSITIVE)
    """GrBAL's adaptation step size (its code: 0.01)."""
    gru_hidden: int = ranged(128, POSITIVE)
    """ReBAL's GRU width."""
    rollout_weight: float = ranged(0.0, NON_NEGATIVE)
    """FADM's open-loop K-step error term (0: one-step error only)."""
    lr: float = ranged(1e-3, POSITIVE)
    horizon: int = ranged(8, POSITIVE)
    """Planning horizon in control steps (GrBAL's code: 10)."""
    candidates: int = ranged(200, POSITIVE)
    """Action sequences per planning iteration (GrBAL's code: about 1,000)."""
    plan_iterations: int = ranged(1, POSITIVE)
    """CEM iterations; 1 with ``top_k=1`` is random shooting (GrBAL, ReBAL)."""
    top_k: int = ranged(1, POSITIVE)
    """Elite sequences per CEM iteration."""
    resume: str | None = None
    """A checkpoint of this recipe to continue from (model, optimizer, transitions, counters, RNG)."""


METHOD = register(Method.of(Config, color="C9", order=9))


PRESETS = {
    "smoke": dict(rounds=2, fit_updates=3, batch_size=4, history=4, future=4, episode_seconds=0.5,
                  hidden=(32, 32), gru_hidden=8, horizon=3, candidates=16, eval_seeds=(0,), eval_seconds=0.5,
                  logger="none"),
    "quick": {},
    "paper": dict(rounds=100, fit_updates=500, hidden=(512, 512), horizon=10, candidates=1000),
}


def parse(argv: list[str] | None = None, config_class: type = Config, presets: dict | None = None) -> Config:
    return parse_config(config_class, presets or PRESETS, argv)


def validate(cfg: Config) -> None:
    check_numbers(cfg)
    check_choices(cfg, {"experiment": ("forward",), "learner": LEARNERS, "logger": LOGGERS,
                        "residual": ("joint",)})
    if cfg.top_k > cfg.candidates:
        raise ConfigError(f"top-k {cfg.top_k} is more than candidates {cfg.candidates}; "
                          "valid: top-k <= candidates")
    make_robot(cfg.robot, cfg.urdf)


def round_faults(tasks: list[str], round_index: int, rounds: int, rng: np.random.Generator,
                 kind: str = "stuck"):
    """One fault per training task at the curriculum level of this round's share of training."""
    level = level_for_progress(round_index / rounds)
    return [task_fault(t, level, rng, kind) for t in tasks], level


def main(cfg: Config) -> dict:
    validate(cfg)
    state = load_checkpoint(cfg.resume, expected=Config.checkpoint_format) if cfg.resume else None
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(learner_threads(cfg.torch_threads))
    robot = make_robot(cfg.robot, cfg.urdf)
    tasks = training_tasks(cfg.experiment, "train")
    name = run_name(cfg, robot.name, state)
    run_dir = open_run_dir(cfg, name)
    config = dataclasses.asdict(cfg)

    # Env settings, learner, optimizer and the transition store.
    env_config = EnvConfig(episode_seconds=cfg.episode_seconds, speed=cfg.speed)
    learner = learner_from_config(config)
    optimizer = torch.optim.Adam(learner.trainable_parameters(), lr=cfg.lr)
    window = cfg.history + cfg.future
    capacity = cfg.rounds * len(tasks) * env_config.max_steps
    store = make_store(capacity, window=window, batch_size=cfg.batch_size)
    rng = np.random.default_rng(cfg.seed)
    log, timer = MetricLog(cfg.logger, run_dir, name, config), RunClock()
    done_rounds, frames, updates, next_episode = 0, 0, 0, 0
    if state is not None:
        learner.load_state_dict(state["learner"])
        optimizer.load_state_dict(state["optimizer"])
        store.extend(TensorDict(state["transitions"], batch_size=[len(state["transitions"]["s"])]))
        done_rounds, frames, updates, next_episode = (state[k] for k in ("rounds", "frames", "updates",
                                                                          "episodes"))
        rng.bit_generator.state = state["numpy_rng"]
        set_rng_state(state["rng"])
        timer = RunClock(state["timer"])
    last_path = os.path.join(run_dir, "checkpoints", "last.pt")

    bar = tqdm(total=cfg.rounds, initial=done_rounds, desc=f"{cfg.method} rounds", dynamic_ncols=True)
    for round_index in range(done_rounds, cfg.rounds):
        # Collect: one episode per training task with the current model (round 0: random).
        faults, level = round_faults(tasks, round_index, cfg.rounds, rng, cfg.fault_kind)
        controller = make_controller(config, learner, env_config.target_vel, random=round_index == 0,
                                     record=True, seed=cfg.seed * 1_000 + round_index)
        with timer("collect"):
            out = run_episodes(robot, faults, env_config, seed=cfg.seed * 1_000 + round_index,
                               controller=controller, residual=cfg.residual,
                               residual_bound=cfg.residual_bound)
        episodes = controller.episodes()
        next_episode = add_episodes(store, episodes, next_episode)
        frames += sum(e.shape[0] for e in episodes)

        # Fit: standardise on all data so far, then gradient steps on windows of M + K.
        with timer("fit"):
            data = store[:]
            learner.fit_normalizer(data["s"], data["a"], data["s_next"])
            for _ in range(cfg.fit_updates):
                loss = learner.loss(windows(store, cfg.batch_size, window), cfg.history)
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
                updates += 1
        melv = float(np.mean([m["MELV"] for _, m in out]))
        log.log({"train/loss_model": float(loss.detach()), "train/MELV": melv,
                 "train/curriculum_level": level, "frames": frames}, updates)
        bar.update(1)
        bar.set_postfix(loss=f"{float(loss.detach()):.3f}", melv=f"{melv:.2f}", frames=frames)
        save_checkpoint(last_path, {
            "config": config, "learner": learner.state_dict(), "optimizer": optimizer.state_dict(),
            "transitions": store[:].to_dict(), "rounds": round_index + 1, "frames": frames,
            "updates": updates,
            "episodes": next_episode, "numpy_rng": rng.bit_generator.state, "rng": rng_state(),
            "timer": dict(timer.totals), "run_name": name}, format=Config.checkpoint_format)
    bar.close()
    log.write_csv(os.path.join(run_dir, "metrics.csv"))

    # Evaluation: every train and test task at Fig. 3's two cases, Ref-Only vs the MPC.
    learner.eval()
    evaluation = RunSpec(config).evaluation()
    target_vel = evaluation["env_config"].target_vel
    with timer("evaluate"):
        results = evaluate(None, robot, **evaluation, seeds=cfg.eval_seeds, method=cfg.method,
                           residual=cfg.residual, residual_bound=cfg.residual_bound,
                           controller=lambda legs: make_controller(config, learner, target_vel))
    results.update({"run": name, "frames": frames, "updates": updates,
                    "wall_s": {k: round(v, 1) for k, v in timer.totals.items()}})
    finish_run(results, run_dir, robot.name, name, log)
    return {"run_dir": run_dir, "frames": frames, "updates": updates, "results": results}


def cli(config_class: type = Config, presets: dict | None = None) -> None:
    run_recipe(main, config_class, presets or PRESETS, sys.modules[config_class.__module__].__doc__)


if __name__ == "__main__":
    cli()
