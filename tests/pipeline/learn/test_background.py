"""The background process: results due at a fixed round, in order; and the adaptation contexts it
collects are the learner's own on the same weights and seed."""

import dataclasses
import operator

import torch

from pipeline.evaluation.diagnostics import adaptation_contexts, adaptation_contexts_job
from pipeline.learn.agent import Agent
from pipeline.learn.background import BackgroundJobs
from pipeline.learn.runspec import RunSpec
from pipeline.learn.tasks import training_tasks
from pipeline.world.robots import make_robot
from tests.conftest import recipe_module


def test_results_arrive_at_their_round_in_submission_order():
    jobs = BackgroundJobs(operator.mul, lag=2)
    try:
        jobs.submit(0, 2, 3)
        jobs.submit(1, 4, 5)
        assert jobs.drain(1) == [] and jobs.pending == 2  # not due yet, however fast the job was
        assert jobs.drain(2) == [6]
        jobs.submit(2, 6, 7)
        assert jobs.drain(3, everything=True) == [20, 42] and jobs.pending == 0
    finally:
        jobs.shutdown()


def test_background_contexts_equal_the_learners_on_the_same_weights_and_seed():
    module = recipe_module("meta_sac")
    cfg = module.parse(["--preset", "smoke"])
    config = dataclasses.asdict(cfg)
    spec = RunSpec(config)
    torch.manual_seed(4)
    agent = Agent(spec.agent_config())
    tasks = training_tasks(cfg.experiment, cfg.train_tasks)
    here = adaptation_contexts(agent, spec, make_robot(cfg.robot), tasks, 2, seed=50_100)
    jobs = BackgroundJobs(adaptation_contexts_job, lag=1)
    try:
        jobs.submit(0, agent.state_dict(), config, tasks, 2, 50_100)
        (there,) = jobs.drain(1)
    finally:
        jobs.shutdown()
    assert [(t, leg) for t, _, leg in here] == [(t, leg) for t, _, leg in there] and len(here) == len(tasks)
    for (_, a, _), (_, b, _) in zip(here, there):
        assert a.shape == (2, cfg.adapt_steps, a.shape[-1]) and torch.equal(a, b)
    other = adaptation_contexts(agent, spec, make_robot(cfg.robot), tasks, 2, seed=50_200)
    assert not torch.equal(other[0][1], here[0][1])  # the seed matters: the check can fail
