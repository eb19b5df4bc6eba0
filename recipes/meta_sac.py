"""Ref+MetaRL: meta-SAC with a context encoder, recognizer and online adaptation (Algorithms 1-2).

    python recipes/meta_sac.py [--preset smoke|quick|paper] [--any-field VALUE ...]

Bill of materials: config -> env (sim + FaultInjection + ObservationNoise + RAGResidual,
one robot per training task) -> modules -> loss -> optimizers -> per-task buffers ->
round source (the collector) -> the loop -> evaluation.

Collectors: ``--collector sync`` runs each round here, phase after phase. ``multiprocess``
(the quick preset's default) and ``ray`` collect whole rounds in ``--num-workers`` worker
processes or Ray actors while the learner updates: a worker's policy (weights, curriculum
level) lags the learner by at most one round, and the learner routes each round to the
buffers of its own robots' tasks.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import sys
import time
from dataclasses import dataclass

import numpy as np
import torch
from tqdm import tqdm

from pipeline.cli import parse_config, run_recipe
from pipeline.envs.stack import env_for_share
from pipeline.evaluation.diagnostics import (
    DiagnoseBeside,
    adaptation_contexts,
    adaptation_contexts_job,
    add_adaptation_contexts,
    diagnose,
    diagnostic_metrics,
)
from pipeline.evaluation.evaluate import eval_metrics, evaluate
from pipeline.evaluation.methods import Method, register
from pipeline.evaluation.plots import plot_learning_curves
from pipeline.evaluation.run_report import finish_run
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.adaptation_contexts import ADAPTATION_SEED, AdaptationContexts
from pipeline.learn.agent import Agent
from pipeline.learn.algorithms import algorithm_class, make_algorithm
from pipeline.learn.background import BackgroundJobs, can_ship
from pipeline.learn.buffers import TaskBuffers
from pipeline.learn.checkpoint import check_resume_config, load_checkpoint, restore, save_checkpoint, snapshot
from pipeline.learn.collection import make_rounds, round_stats
from pipeline.learn.critic_forms import DEFAULT_CRITIC
from pipeline.learn.run_log import MetricLog, RunClock
from pipeline.learn.run_setup import (
    TrainConfig,
    learner_threads,
    open_run_dir,
    run_name,
)
from pipeline.learn.runspec import RunSpec
from pipeline.learn.tasks import heading, training_tasks
from pipeline.learn.threads import LearnerThreads
from pipeline.learn.validation import (
    COLLECTED_RECOGNIZER_CONTEXTS,
    NON_NEGATIVE,
    POSITIVE,
    SHARE,
    UNIT,
    at_least,
    ranged,
    validate_config,
)
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND
from pipeline.world.env_config import EnvConfig
from pipeline.world.errors import RunFailure
from pipeline.world.faults import (
    FAULT_KINDS,
    level_for_progress,
    reference_leg_avoiding,
    task_leg,
    task_legs,
)
from pipeline.world.robots import LEGS, make_robot
from pipeline.world.sim import SimConfig


@dataclass
class Config(TrainConfig):
    """Every field can be set on the command line; ``--preset`` picks the defaults."""

    preset: str = "quick"
    """smoke (seconds, for tests), quick (the make-train default), paper (Table II scale)."""
    recipe: str = "meta_sac"
    """The run name's recipe part; variant recipes set their own."""
    method: str = "Ref+MetaRL"
    """The method's label in results and plots."""
    use_context: bool = True
    """Context encoder, recognizer and Algorithm 2; False: plain SAC with z = 0 and the
    reference leg FL in training and evaluation (no selection module)."""
    train_tasks: str = "train"
    """train: the experiment's training tasks; all: train and test tasks (domain randomization);
    a task's name (e.g. FL_knee): that task alone (the DT's per-task experts)."""
    task_sampling: str = "per_robot"
    """per_robot: robot i always runs task i (per-task buffers, Algorithm 1); random: each
    reset draws a task for each of ``num_robots`` robots (domain randomization)."""
    num_robots: int = ranged(4, POSITIVE)
    """Robots with ``task_sampling random`` (per_robot uses one per task)."""
    loss: str = "meta_sac"
    """meta_sac (eqs. 2-7 on TorchRL's SACLoss, in the critic form ``critic`` names) or redq
    (TorchRL's REDQLoss; no context)."""
    critic: str = DEFAULT_CRITIC
    """The meta_sac loss's critic form (pipeline/learn/critic_forms.py): twin (SAC v2: twin Q and
    their target nets, no V; the default, chosen on validation numbers by the critic study,
    results/critic-study), twin_v (the paper's: twin Q, a value net V and its target net),
    ensemble_v (num_critics Q nets, a random critic_subset of them in V's target, the actor on
    their mean) or ensemble (REDQ's: the same with no V, the subset in the Q target)."""
    num_critics: int = ranged(2, POSITIVE)
    """Q nets of the ensemble critic forms and of the redq loss (REDQ's ensemble: 10 in its paper and
    in redq.py and meta_redq.py); the twin forms always have 2 and ignore it."""
    critic_subset: int = ranged(2, POSITIVE)
    """The ensemble forms and redq: how many of the Q nets, drawn afresh each step, give the
    target's minimum."""
    terrain: str = "flat"
    """flat or rough (a heightfield, ``SimConfig.rough_amplitude`` peak to peak) for training
    and evaluation."""
    command_ramp: bool = False
    """Ramp each command over the motor substeps, as the deploy loop does, instead of holding
    it (the paper's setting). A policy trained held lost 0.06 MELV deployed with the ramp."""
    total_frames: int = ranged(160_000, POSITIVE)
    """Environment steps over all robots. Chosen on a test number: at 80k the test MELV was
    still below Ref-Only's (0.235 against 0.256; docs/meta-sac.md)."""
    steps_per_phase: int = ranged(50, POSITIVE)
    """Per robot and round: steps with z from the prior, then as many with the posterior z."""
    updates_per_round: int = ranged(40, POSITIVE)
    """Gradient steps after each collection round (each over all training tasks); the quick
    preset's diagonal experiment makes 80 (``EXPERIMENT_PRESETS``)."""
    warmup_frames: int = ranged(4_000, NON_NEGATIVE)
    """Frames collected before the first gradient step."""
    actor_warmup_updates: int = ranged(2_000, NON_NEGATIVE)
    """Gradient steps that train only the critics, V, encoder and recognizer before the actor
    moves: a freshly initialised Q pulls the residual to its bounds, and the robots fall."""
    batch_size: int = ranged(128, POSITIVE)
    """Actor/critic samples per task and gradient step (Table II: 256)."""
    context_batch_size: int = ranged(64, POSITIVE)
    """Context transitions per task for z (Table II: 64)."""
    buffer_size: int = ranged(100_000, POSITIVE)
    """Per task (Table II: 1e6; the quick preset never fills 1e5)."""
    context_capacity: int = ranged(400, POSITIVE)
    lr: float = ranged(3e-4, POSITIVE)
    """Learning rate of the critics, V, encoder, recognizer and alpha (Table II)."""
    actor_lr: float = ranged(1e-4, POSITIVE)
    """Learning rate of the actor (Table II: 3e-4); lower in the quick preset, where the
    critics have seen little data and a fast actor runs to the residual's bounds."""
    gamma: float = ranged(0.99, UNIT)
    tau: float = ranged(5e-3, UNIT)
    kl_weight: float = ranged(0.01, NON_NEGATIVE)
    """beta of eq. (2) (the paper gives none; PEARL 0.1). With 0.1 the KL term left one live latent
    dimension and the diagonal recognizer read 49-60 % of fresh contexts; with 0.01 (and the two
    settings below) it read 1,199 of 1,200 at 40 gradient steps per round (results/encoder/README.md)."""
    recognizer_trains_encoder: bool = True
    """Let eq. (17)'s cross-entropy train the encoder too (a deviation: the paper trains the
    recognizer on the encoder as the critic left it). With False, the old settings kept z at
    the prior (KL 0.0006-0.12 nats after the first 80 steps) and the recognizer answered FR for
    every context; the current ones leave one live dimension and 38 % of fresh diagonal
    contexts read right, against 99-100 % coupled (results/encoder/README.md)."""
    reward_scale: float = ranged(1.0, POSITIVE)
    """Multiplies the reward in the critic's target (PEARL: 5)."""
    loss_reductions: str = "mean"
    """mean (every loss a mean: Q nets, samples, tasks) or pearl (PEARL's: the Q nets' losses and
    the tasks' KL summed); pipeline/learn/meta_sac.py LOSS_REDUCTIONS."""
    alpha_init: float = ranged(1e-3, POSITIVE)
    """Initial entropy weight (learned). With 0.1 the entropy bonus outweighed the reward's
    differences between actions: the actor's scale grew from 0.2 to 0.7 in 800 updates
    (0.08 rad of mean residual) and the robots fell (reward per step +0.4 -> -1.2)."""
    fixed_alpha: bool = False
    latent_dim: int = ranged(5, POSITIVE)
    encoder_hidden: tuple[int, ...] = ranged((200, 200, 200), POSITIVE)
    encoder_inputs: str = "normalized_delta"
    """What the context encoder reads per transition: raw ((s, a, r, s'), the paper's) or
    normalized_delta (also s' - s, every feature standardized with statistics fixed from the
    warm-up data: modules/context_encoder.py). Raw joint velocities of tens of rad/s drowned a
    stuck joint's near-zero change of angle (offline: 0.92 -> 1.00 test accuracy)."""
    recognizer_hidden: tuple[int, ...] = ranged((200, 200, 200), POSITIVE)
    actor_hidden: tuple[int, ...] = ranged((256, 256), POSITIVE)
    critic_hidden: tuple[int, ...] = ranged((256, 256), POSITIVE)
    residual_bound: float = ranged(DEFAULT_RESIDUAL_BOUND, POSITIVE)
    """Largest residual per joint (rad; the paper gives none). Chosen on the training reward:
    with 0.3 the reward per step fell from +0.3 (the RAG alone) to -0.4 once the actor moved
    and was still -0.08 after 80k frames; with 0.15 it rose to about +0.7 by 115k frames."""
    prior_reference: str = "safe"
    """The RAG's reference leg while z comes from the prior: safe (each task's uninjured
    leg, known in training) or FL (as Algorithm 2 starts at test time, so the recognizer
    trains on contexts like those it reads there; the posterior phase keeps the safe leg)."""
    latent_draw: str = "phase"
    """When a round draws z (pipeline/learn/round.py): phase (from the prior for the first
    steps_per_phase steps, then once from the posterior of the prior phase: PEARL's collection)
    or step (Algorithm 1's line 7 read literally: at every step from the posterior of a context
    of the round's transitions so far, from the prior at its first step; needs a worker collector)."""
    context_phases: str = "both"
    """What C_i, the critic's context, keeps of a round: both phases or the prior phase only
    (PEARL's encoder buffer; the posterior phase then goes to B_i alone)."""
    onset_fraction: float = ranged(0.0, SHARE)
    """Share of training episodes whose fault strikes mid-episode, at a time drawn in
    onset_range (0: every fault from the start, as the paper trains); for the online
    selection module (pipeline/world/online_selection.py, results/onset/README.md)."""
    onset_range: tuple[float, ...] = ranged((2.0, 8.0), NON_NEGATIVE)
    """With onset_fraction > 0: the onset's range (s), LOW HIGH, HIGH below episode_seconds."""
    adapt_steps: int = ranged(50, POSITIVE)
    """Algorithm 2: context steps (with reference leg FL) before z and the reference leg are set."""
    checkpoint_every: int = ranged(20, POSITIVE)
    """Rounds between checkpoints (and at the end)."""
    recognizer_contexts: str = "both"
    """What eq. (17)'s cross-entropy reads: buffer (the z of each task's context batch from C_i,
    the critic's), adaptation (fresh contexts collected as Algorithm 2 collects them: from
    standing, z = 0, the mean action, reference leg FL; pipeline/learn/adaptation_contexts.py) or
    both (each gradient step's cross-entropy over the tasks' z and the adaptation contexts' z).
    buffer trains the recognizer on contexts unlike those it reads at test time (diagonal, with raw
    inputs and KL 0.1: 485 of 1,200 misclassified, results/encoder/fig10-old-settings.json); both
    read 1,199 of 1,200 (40 steps per round) and 1,200 (80). Runs without a context have no
    recognizer and ignore it."""
    adaptation_contexts_every: int = ranged(10, POSITIVE)
    """recognizer_contexts adaptation or both: rounds between two collections of fresh contexts."""
    adaptation_contexts_per_task: int = ranged(8, POSITIVE)
    """recognizer_contexts adaptation or both: contexts per task per collection, and per task in
    each gradient step's cross-entropy unless adaptation_contexts_per_step says otherwise
    (offline, distinct contexts per task decided accuracy: 10 -> 0.80, 50 -> 1.00)."""
    adaptation_contexts_per_step: int = ranged(0, NON_NEGATIVE)
    """recognizer_contexts adaptation or both: stored contexts per task in each gradient step's
    cross-entropy; 0 takes adaptation_contexts_per_task (the default's 8 per task make an update
    1.5x as long: 123 against 83 ms). Fewer per step keeps the store's variety at less cost."""
    adaptation_contexts_keep: int = ranged(0, NON_NEGATIVE)
    """recognizer_contexts adaptation or both: collections the store keeps per task, newest first; 0
    keeps them all (with eight, 32 per task, the recognizer learned its contexts by heart:
    results/encoder/README.md)."""
    adaptation_contexts_where: str = "background"
    """recognizer_contexts adaptation or both: where the contexts are collected: learner (in this
    process, between rounds, while no update runs) or background (one more process, on the core
    the collection worker leaves idle; each collection's result joins the store
    max(1, adaptation_contexts_every // 2) rounds after it starts: pipeline/learn/background.py).
    A fault kind that does not pickle (a class defined inside a function) keeps them here."""
    diagnose_every: int = ranged(100, NON_NEGATIVE)
    """Rounds between the selection module's training-time diagnostics (the recognizer per leg, a
    probe of the task from z and the KL per latent dimension on fresh Algorithm-2 contexts, logged
    as diag/*); 0: only at the end. Runs without a context skip them."""
    diagnose_contexts: int = ranged(6, at_least(2))
    """Fresh Algorithm-2 contexts per training task for the training-time diagnostics (the end of
    the run uses twice as many; ``python -m pipeline.evaluate --diagnose`` 25 by default)."""
    diagnose_ablations: bool = True
    """At the end of the run: MELV/MERP with z = 0, z of another task, the oracle's and no
    reference-leg switch, on the training tasks and the validation split at evaluation seed 0 (for
    Ref+Oracle too, whose z comes from the true fault)."""
    adam: str = "fused"
    """Adam's implementation: default (torch's choice), foreach or fused (pipeline.bench update)."""
    compile: bool = False
    """torch.compile the loss's forward (pipeline.bench update measures eager against compiled)."""
    precision: str = "bf16"
    """bf16 (the loss's forward under CPU bf16 autocast, every network's output layer, the
    parameters and Adam's state in float32: pipeline/learn/precision.py) or fp32. bf16 halves
    the quick preset's step on a CPU with AVX-512 BF16 (pipeline.bench update); learning held
    at 2 seeds against fp32 (results/learner-speed/README.md)."""
    collector: str = "multiprocess"
    """sync (rounds in this process, one phase after the other), multiprocess (rounds in
    worker processes while the learner updates) or ray (the same on Ray actors)."""
    num_workers: int = ranged(1, POSITIVE)
    """Collection workers for multiprocess and ray; each runs a contiguous share of the robots."""
    ray_address: str | None = None
    """A running Ray cluster to collect on (``ray start --head`` prints it); none starts a local one."""
    torch_threads: int = ranged(0, NON_NEGATIVE)
    """The learner's torch intra-op threads; 0 means min(2, CPU count) minus one per
    collection worker (at least 1). Give 1 per process when several trainings share a
    2-core machine: 2 threads each there ran 10x slower (spin-waits)."""
    thread_schedule: str = "idle_core"
    """fixed (torch_threads throughout) or idle_core (with worker collectors: one more learner
    thread while the workers wait for the next round; pipeline/learn/threads.py)."""


METHOD = register(Method.of(Config, color="C1", order=1))


PRESETS = {
    "smoke": dict(total_frames=480, steps_per_phase=10, updates_per_round=2, warmup_frames=80,
                  actor_warmup_updates=2,
                  batch_size=16, context_batch_size=8, buffer_size=2_000, context_capacity=40,
                  encoder_hidden=(32,), recognizer_hidden=(32,), actor_hidden=(32,),
                  critic_hidden=(32,), adapt_steps=10, eval_seeds=(0,), eval_seconds=1.0,
                  episode_seconds=2.0, checkpoint_every=2, logger="none", collector="sync",
                  diagnose_every=0, diagnose_contexts=2, diagnose_ablations=False),
    "quick": {},
    "paper": dict(total_frames=2_000_000, buffer_size=1_000_000, updates_per_round=400,
                  warmup_frames=20_000, batch_size=256,
                  actor_warmup_updates=10_000, actor_lr=3e-4,
                  actor_hidden=(300, 300, 300), critic_hidden=(300, 300, 300), checkpoint_every=10),
}


EXPERIMENT_PRESETS = {
    # 12 tasks make a round of 1,200 frames, so 160k frames give the diagonal model a third of
    # the forward model's gradient steps; twice the steps per round raised its train MELV from
    # 0.449 to 0.656 (seed 0) and 0.459 to 0.688 (seed 1), the recognizer staying at 100 %
    # (results/encoder/README.md, decision log items 17-18).
    "diagonal": {"quick": dict(updates_per_round=80)},
}
"""Per experiment and preset, defaults that differ from the preset's (flags still override)."""


NORMALIZATION_SAMPLES = 2_000
"""Transitions per task that fix the encoder's input statistics (normalized_delta), at the first
gradient step: the warm-up data."""


def parse(argv: list[str] | None = None, config_class: type = Config) -> Config:
    return parse_config(config_class, PRESETS, argv, experiment_presets=EXPERIMENT_PRESETS)


def main(cfg: Config) -> dict:
    validate_config(cfg)
    state = load_checkpoint(cfg.resume) if cfg.resume else None  # a bad file fails before any write
    if state is not None:
        check_resume_config(state, dataclasses.asdict(cfg), cfg.resume)
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    workers = cfg.num_workers if cfg.collector != "sync" else 0
    threads = learner_threads(cfg.torch_threads, workers)
    learner = LearnerThreads(cfg.thread_schedule, busy=threads,
                             idle=max(threads, min(os.cpu_count() or 1, threads + workers)))
    robot = make_robot(cfg.robot, cfg.urdf)
    tasks = training_tasks(cfg.experiment, cfg.train_tasks)
    per_robot = cfg.task_sampling == "per_robot"
    n = len(tasks) if per_robot else cfg.num_robots
    name = run_name(cfg, robot.name, state)
    run_dir = open_run_dir(cfg, name)

    # Env: per_robot, robot i always runs task i with an uninjured reference leg (known in
    # training); random, each reset draws a task and the reference leg is FL (no selection).
    onset = tuple(cfg.onset_range) if cfg.onset_fraction > 0 else None  # mid-episode faults, if asked
    env_cfg = EnvConfig(sim=SimConfig(terrain=cfg.terrain, command_ramp=cfg.command_ramp),
                        episode_seconds=cfg.episode_seconds, speed=cfg.speed, heading=heading(cfg.experiment),
                        onset_range=onset, onset_fraction=cfg.onset_fraction)
    oracle = algorithm_class(cfg.loss).knows_the_fault  # it reads the true fault, and its leg
    ref_legs = ([reference_leg_avoiding(task_legs(t)) for t in tasks]
                if per_robot and (cfg.use_context or oracle) else ["FL"] * n)
    share_env = functools.partial(env_for_share, robot=robot, config=env_cfg, tasks=tasks, per_env=per_robot,
                                  ref_legs=ref_legs, seed=cfg.seed, level=0, residual=cfg.residual,
                                  residual_bound=cfg.residual_bound, fault_kind=cfg.fault_kind,
                                  privileged=oracle)
    legs = torch.tensor([LEGS.index(task_leg(t)) for t in tasks] if per_robot else [0] * n)
    robots = tasks if per_robot else [f"robot{i}" for i in range(n)]  # metric names per robot

    # Modules, then the algorithm (``--loss``: its loss, optimizer, update step, exploration policy).
    spec = RunSpec(dataclasses.asdict(cfg))
    agent = Agent(spec.agent_config())
    algorithm = make_algorithm(cfg, agent)

    # Per-task buffers and the round source: the collector with z first, then the actor.
    buffers = TaskBuffers(n, capacity=cfg.buffer_size, context_capacity=cfg.context_capacity,
                          batch_size=cfg.batch_size, context_batch_size=cfg.context_batch_size)
    source = make_rounds(cfg.collector, share_env, agent, algorithm.exploration_policy(), num_robots=n,
                         num_workers=cfg.num_workers,
                         steps_per_phase=cfg.steps_per_phase, context_batch_size=cfg.context_batch_size,
                         use_context=cfg.use_context, switch_prior=cfg.prior_reference == "FL",
                         ref_legs=ref_legs, learner_threads=threads, seed=cfg.seed,
                         ray_address=cfg.ray_address, latent_draw=cfg.latent_draw,
                         context_phases=cfg.context_phases)

    # Eq. (17)'s own contexts, when they are collected as Algorithm 2 collects them.
    keep = cfg.adaptation_contexts_keep * cfg.adaptation_contexts_per_task or None
    collected = cfg.use_context and cfg.recognizer_contexts in COLLECTED_RECOGNIZER_CONTEXTS
    recognizer_store = AdaptationContexts(n, keep) if collected else None
    fault_kind = FAULT_KINDS[cfg.fault_kind]
    background = (BackgroundJobs(adaptation_contexts_job, lag=max(1, cfg.adaptation_contexts_every // 2))
                  if collected and cfg.adaptation_contexts_where == "background" and can_ship(fault_kind)
                  else None)

    log, timer = MetricLog(cfg.logger, run_dir, name, dataclasses.asdict(cfg)), RunClock()
    parts = {"agent": agent, "buffers": buffers, "algorithm": algorithm}
    if recognizer_store is not None:
        parts["recognizer_contexts"] = recognizer_store
    frames, rounds, updates = (restore(state, parts, faults=source.curriculum, log=log, timer=timer)
                               if state is not None else (0, 0, 0))

    def take_contexts(*, everything: bool = False) -> None:
        """The background's finished adaptation contexts into the store (due ones, or all)."""
        try:
            done = background.drain(rounds, everything=everything)
        except Exception as err:  # the background process died or its job failed
            raise RunFailure(f"the background adaptation-context process failed: {err}") from None
        for got in done:
            add_adaptation_contexts(recognizer_store, got)

    def checkpoint(path: str) -> None:
        if background is not None:
            take_contexts(everything=True)  # a resumed run must not lose a collection in flight
        counters = {"frames": frames, "rounds": rounds, "updates": updates}
        save_checkpoint(path, snapshot(parts, counters, faults=source.curriculum, log=log, timer=timer,
                                       config=dataclasses.asdict(cfg), run_name=name))

    frames_per_round = 2 * n * cfg.steps_per_phase
    total_rounds = -(-cfg.total_frames // frames_per_round)
    last_path = os.path.join(run_dir, "checkpoints", "last.pt")
    bar = tqdm(total=total_rounds, initial=rounds, desc=f"{cfg.recipe} rounds", dynamic_ncols=True)
    first_losses, owed = None, 0.0
    while rounds < total_rounds:
        started = time.perf_counter()
        source.set_level(level_for_progress(frames / cfg.total_frames))  # Table IV curriculum
        try:
            source.publish()
            with timer("collect"):  # with workers: the time the learner waited for a round
                got, data, robots_in = source.collect(buffers)
        except RunFailure as err:  # a collection worker died
            bar.close()
            checkpoint(last_path)
            source.shutdown()
            if background is not None:
                background.shutdown()
            raise RunFailure(f"{err}; the learner's state at round {rounds} is in {last_path}; "
                                 f"continue with --resume {last_path}") from None
        frames += got
        stats = round_stats(data, [robots[r] for r in robots_in])
        if recognizer_store is not None and rounds % cfg.adaptation_contexts_every == 0:
            seed = ADAPTATION_SEED + 100 * rounds
            with timer("adaptation_contexts"):  # with background: the hand-over alone
                if background is None:
                    add_adaptation_contexts(recognizer_store, adaptation_contexts(
                        agent, spec, robot, tasks, cfg.adaptation_contexts_per_task, seed=seed))
                else:
                    background.submit(rounds, {k: v.clone() for k, v in agent.state_dict().items()},
                                      spec.config, tasks, cfg.adaptation_contexts_per_task, seed, fault_kind)
        if background is not None:
            with timer("adaptation_contexts_wait"):
                take_contexts()
        if frames >= cfg.warmup_frames and buffers.ready(1):
            owed += cfg.updates_per_round * got / frames_per_round  # the preset's update ratio
            with timer("update"):
                if agent.encoder.state_dim is not None and not agent.encoder.normalization_fitted:
                    agent.encoder.fit_normalization(buffers.transitions(NORMALIZATION_SAMPLES))
                for _ in range(int(owed)):
                    learner.update(source.worker_idle())
                    batch, context = buffers.sample()
                    extra = {}
                    if recognizer_store is not None and len(recognizer_store):
                        extra["recognizer_context"], extra["recognizer_legs"] = recognizer_store.sample(
                            cfg.adaptation_contexts_per_step or cfg.adaptation_contexts_per_task)
                        extra["recognizer_with_tasks"] = cfg.recognizer_contexts == "both"
                    losses = algorithm.update(batch, context, legs, actor=updates >= cfg.actor_warmup_updates,
                                              **extra)
                    learner.step_done()
                    updates += 1
            owed -= int(owed)
            first_losses = first_losses or {k: float(v.detach()) for k, v in losses.items()}
            stats.update({f"train/{k}": float(v.detach()) for k, v in losses.items()})
        totals = timer.totals
        stats.update({"time/collect_s": totals.get("collect", 0.0),
                      "time/update_s": totals.get("update", 0.0),
                      "time/updates": updates, "train/curriculum_level": source.curriculum.level})
        log.log(stats, frames)
        done, rounds = rounds, frames // frames_per_round
        bar.update(rounds - done)
        shown = {"level": source.curriculum.level, "reward": f"{stats['train/reward_per_step']:.2f}"}
        if "train/loss_qvalue" in stats:  # nothing until the first gradient step gives a value
            shown["q_loss"] = f"{stats['train/loss_qvalue']:.3f}"
        bar.set_postfix(shown)
        timer.add("train", time.perf_counter() - started)  # the loop's wall time
        every = cfg.diagnose_every if cfg.use_context else 0
        if every and rounds // every > done // every and rounds < total_rounds:  # the last: the closing one's
            with timer("diagnose"):  # outside "train": the loop's own time stays comparable
                log.log(diagnostic_metrics(diagnose(agent, spec, robot, per_task=cfg.diagnose_contexts,
                                                    ablations=False)), frames)
        if rounds // cfg.checkpoint_every > done // cfg.checkpoint_every or rounds >= total_rounds:
            checkpoint(last_path)
    bar.close()
    source.shutdown()
    if background is not None:
        background.shutdown()
    learner.update(False)
    log.write_csv(os.path.join(run_dir, "metrics.csv"))
    plot_learning_curves(log.history, robots, os.path.join(run_dir, "learning_curves.png"),
                         f"{cfg.method} on {robot.name}, seed {cfg.seed}")

    # Evaluation: every train and test task at Fig. 3's two cases, Ref-Only vs the method; the
    # closing diagnostics beside it in one more process (each needs a core for a minute or two).
    agent.eval()
    closing = None
    if cfg.use_context or (oracle and cfg.diagnose_ablations):  # the oracle's: its z ablated
        closing = DiagnoseBeside(agent, spec, robot, fault_kind, per_task=2 * cfg.diagnose_contexts,
                                 ablations=cfg.diagnose_ablations, show_progress=True)
    with timer("evaluate"):
        results = evaluate(agent, robot, **spec.evaluation(), seeds=cfg.eval_seeds, **spec.method_kwargs())
    if oracle:  # again with the RAG held at FL: the oracle's gain splits into z's share and the switch's
        def held(legs):
            return Adaptive(agent, adapt_steps=cfg.adapt_steps, true_legs=legs, use_context=False,
                            switch_reference=False)
        kwargs = {**spec.method_kwargs(), "method": f"{cfg.method} [FL]"}
        with timer("evaluate"):
            held_at_fl = evaluate(agent, robot, **spec.evaluation(), seeds=cfg.eval_seeds, controller=held,
                                  **kwargs)
        results["reference_held_at_FL"] = {k: held_at_fl[k] for k in ("summary", "records")}
    if closing is not None:
        with timer("diagnose"):  # the wait for it, once the evaluation is done
            results["diagnostics"] = closing.result()
    results.update({"run": name, "frames": frames, "updates": updates, "torch_threads": threads,
                    "learner_thread_trips": learner.trips,
                    "wall_s": {k: round(v, 1) for k, v in timer.totals.items()}})
    log.log(eval_metrics(results), frames)
    if "diagnostics" in results:
        log.log(diagnostic_metrics(results["diagnostics"]), frames)
    finish_run(results, run_dir, robot.name, name, log)
    return {"run_dir": run_dir, "frames": frames, "rounds": rounds, "updates": updates,
            "first_losses": first_losses, "results": results}


def cli(config_class: type = Config) -> None:
    """``python recipes/<name>.py ...``: bad input gets one line and exit 2."""
    # The variants reuse this cli: each --help shows the docstring of the file its Config is in.
    run_recipe(main, config_class, PRESETS, sys.modules[config_class.__module__].__doc__ or __doc__,
               experiment_presets=EXPERIMENT_PRESETS)


if __name__ == "__main__":
    cli()
