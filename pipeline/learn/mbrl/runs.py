"""What a model-based run's config builds (its learner and MPC controller), its transition
store, and reading its checkpoints back (evaluation, Table V)."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from pipeline.learn import dt_dataset
from pipeline.learn.mbrl.controller import MPCController
from pipeline.learn.mbrl.learners import S_NEXT, A, Learner, S, make_learner
from pipeline.learn.mbrl.planning import STATE_DIM
from pipeline.world import keys

MBRL_FORMAT = "motorstuck-mbrl/1"


def learner_from_config(config: dict) -> Learner:
    return make_learner(config["learner"], hidden=tuple(config["hidden"]), members=config["members"],
                        bound=config["residual_bound"], inner_lr=config["inner_lr"],
                        gru_hidden=config["gru_hidden"], rollout_weight=config["rollout_weight"])


def make_controller(config: dict, learner: Learner, target_vel, *, random: bool = False,
                    record: bool = False, seed: int = 0) -> MPCController:
    c = config
    return MPCController(learner, bound=c["residual_bound"], target_vel=target_vel, history=c["history"],
                         horizon=c["horizon"], candidates=c["candidates"], iterations=c["plan_iterations"],
                         top_k=c["top_k"], random=random, record=record, seed=seed)


def mpc_from_payload(state: dict) -> tuple[Learner, dict]:
    """(learner with a loaded checkpoint's weights, the run's config)."""
    learner = learner_from_config(state["config"])
    learner.load_state_dict(state["learner"])
    return learner.eval(), state["config"]


def make_store(capacity: int, *, window: int, batch_size: int):
    """Transitions of every robot's episodes, sampled as windows of ``window`` consecutive
    transitions of one episode (TorchRL's ``SliceSampler``, as the DT's contexts)."""
    return dt_dataset.make_buffer(capacity, context=window, batch_size=batch_size)


def add_episodes(store, episodes: list[TensorDict], first_id: int) -> int:
    """Append ``episodes`` under consecutive episode ids from ``first_id``; returns the next id."""
    pieces = []
    for i, episode in enumerate(episodes):
        if episode.shape[0]:
            pieces.append(episode.set(keys.EPISODE, torch.full((episode.shape[0],), first_id + i,
                                                                dtype=torch.int64)))
    if pieces:
        store.extend(torch.cat(pieces))
    return first_id + len(episodes)


def windows(store, batch_size: int, window: int) -> dict:
    batch = dt_dataset.sample_contexts(store, batch_size, window)
    return {k: batch[k] for k in (S, A, S_NEXT)}


def mpc_step(learner: Learner, config: dict):
    """``plan()``: one control step of the config's MPC for one robot whose last M transitions
    are known (zeros: the cost does not depend on the values), returning its residual."""
    controller = make_controller(config, learner, (config["speed"], 0.0))
    controller.reset(None)
    step = {S: torch.zeros(1, STATE_DIM), A: torch.zeros(1, 12), S_NEXT: torch.zeros(1, STATE_DIM)}
    controller.past = [step] * config["history"]
    td = TensorDict({keys.OBSERVATION_ACTOR: torch.zeros(1, keys.STATE_DIM), keys.Q_REF: torch.zeros(1, 12)},
                    batch_size=[1])

    def plan():
        return controller.act(td)[keys.ACTION][0].numpy()
    return plan
