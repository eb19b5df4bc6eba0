"""The algorithm interface's contract, over every registered algorithm (pipeline/learn/algorithms/):
a micro update moves the parameters, ``state_dict`` round-trips, the exploration policy acts on a
state inside the residual's bound, and the config check names the algorithm."""

import dataclasses

import pytest
import torch
from tensordict import TensorDict

from pipeline.evaluation.methods import methods
from pipeline.learn.agent import Agent
from pipeline.learn.algorithms import Algorithm, algorithm_class, algorithms, make_algorithm, register
from pipeline.learn.buffers import transition_dim
from pipeline.learn.runspec import RunSpec
from pipeline.learn.validation import validate_config
from pipeline.world import keys
from pipeline.world.errors import ConfigError
from pipeline.world.faults import fault_vector_dim
from recipes import meta_sac
from tests.pipeline.learn.test_meta_sac import C, T, _batch

NAMES = sorted(algorithms())


def _config(name: str):
    """The smoke config of the first recipe that trains with algorithm ``name`` (an algorithm no
    recipe uses fails here: nothing would run it)."""
    recipe = next(m for m in methods() if m.loss == name)
    argv = ["--preset", "smoke", "--num-critics", "4", "--adam", "default"]
    return meta_sac.parse(argv, recipe.config_class)


def _algorithm(name: str, seed: int = 0) -> Algorithm:
    torch.manual_seed(seed)
    cfg = _config(name)
    validate_config(cfg)
    return make_algorithm(cfg, Agent(RunSpec(dataclasses.asdict(cfg)).agent_config()))


def _inputs():
    """A batch of two tasks, with the true fault's vector an oracle's env writes (others ignore it)."""
    torch.manual_seed(7)
    batch = _batch()
    for key in (keys.FAULT_VECTOR, (keys.NEXT, keys.FAULT_VECTOR)):
        batch.set(key, torch.rand(*batch.shape, fault_vector_dim()))
    return batch, torch.randn(T, C, transition_dim()), torch.tensor([0, 1])


def test_the_registry_finds_every_algorithm_file():
    assert {"meta_sac", "redq"} <= set(NAMES)
    assert all(algorithms()[n].name == n for n in NAMES)
    with pytest.raises(ConfigError, match="unknown loss 'ppo'; valid choices: .*meta_sac"):
        algorithm_class("ppo")


@pytest.mark.parametrize("name", NAMES)
def test_a_micro_update_moves_the_actor_and_the_critics(name):
    algorithm = _algorithm(name)
    actor = [p.clone() for p in algorithm.agent.actor.parameters()]
    # The Q nets train as the loss's stacked copies (TorchRL's functional params), not the agent's.
    critics = {k: v.clone() for k, v in algorithm.loss.state_dict().items() if "qvalue_network_params" in k
               and "target" not in k}
    assert critics
    for _ in range(4):  # an algorithm with a delayed actor moves it within a few steps
        losses = algorithm.update(*_inputs(), actor=True)
    assert "loss_qvalue" in losses.keys() and torch.isfinite(losses["loss_qvalue"])
    assert any(not torch.equal(a, b) for a, b in zip(actor, algorithm.agent.actor.parameters()))
    now = algorithm.loss.state_dict()
    assert any(not torch.equal(v, now[k]) for k, v in critics.items())


@pytest.mark.parametrize("name", NAMES)
def test_the_critic_warm_up_leaves_the_actor_alone(name):
    algorithm = _algorithm(name)
    actor = [p.clone() for p in algorithm.agent.actor.parameters()]
    algorithm.update(*_inputs(), actor=False)
    assert all(torch.equal(a, b) for a, b in zip(actor, algorithm.agent.actor.parameters()))


@pytest.mark.parametrize("name", NAMES)
def test_state_dict_round_trips_into_a_fresh_algorithm(name):
    trained = _algorithm(name)
    for _ in range(3):
        trained.update(*_inputs())
    fresh = _algorithm(name, seed=1)
    fresh.agent.load_state_dict(trained.agent.state_dict())
    fresh.load_state_dict(trained.state_dict())
    assert set(trained.state_dict()) == set(Algorithm.STATE_KEYS)
    torch.manual_seed(3)
    a = trained.update(*_inputs())
    torch.manual_seed(3)
    b = fresh.update(*_inputs())
    assert torch.equal(a["loss_qvalue"], b["loss_qvalue"])  # same weights, same Adam state, same step


@pytest.mark.parametrize("name", NAMES)
def test_the_exploration_policy_acts_on_one_state_within_the_bound(name):
    algorithm = _algorithm(name)
    bound = algorithm.cfg.residual_bound
    td = TensorDict({keys.OBSERVATION_ACTOR: torch.randn(1, keys.STATE_DIM),
                     keys.OBSERVATION: torch.randn(1, keys.STATE_DIM),
                     keys.Z: torch.zeros(1, algorithm.cfg.latent_dim),
                     keys.FAULT_VECTOR: torch.rand(1, fault_vector_dim())}, [1])
    action = algorithm.exploration_policy()(td)[keys.ACTION]
    assert action.shape == (1, 12) and action.abs().max() <= bound


def test_a_new_algorithm_is_one_decorated_class_and_a_taken_name_is_refused():
    @register
    class Copy(Algorithm):
        name = "test_copy_of_meta_sac"
        build_loss = algorithm_class("meta_sac").build_loss

    try:
        assert algorithm_class("test_copy_of_meta_sac") is Copy
        with pytest.raises(ValueError, match="taken"):
            register(type("Other", (Algorithm,), {"name": "test_copy_of_meta_sac"}))
    finally:
        from pipeline.learn import algorithms as registry

        registry._REGISTERED.pop("test_copy_of_meta_sac")


def test_an_algorithm_without_a_context_refuses_a_context_run():
    cfg = meta_sac.parse(["--preset", "smoke", "--loss", "redq"])
    with pytest.raises(ConfigError, match="loss redq has no context encoder; valid: --no-use-context"):
        validate_config(cfg)
