"""Eq. (17) on contexts collected as Algorithm 2 collects them: the store, the loss, the recipe."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from pipeline.learn.adaptation_contexts import AdaptationContexts
from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.buffers import transition_dim
from pipeline.learn.meta_sac import MetaSACLoss
from pipeline.learn.validation import ConfigError
from tests.conftest import MICRO, recipe_module
from tests.pipeline.learn.test_meta_sac import _batch

SMALL = AgentConfig(encoder_hidden=(16,), recognizer_hidden=(16,), actor_hidden=(16,), critic_hidden=(16,))


def test_the_store_keeps_the_newest_contexts_of_each_task_and_labels_them():
    store = AdaptationContexts(num_tasks=2, capacity=3)
    store.add(0, torch.arange(4.0)[:, None, None].expand(4, 5, 2), "FL")  # contexts 0..3 of task 0
    assert len(store) == 3 and [float(c[0, 0]) for c in store.contexts[0]] == [1.0, 2.0, 3.0]
    contexts, legs = store.sample(6, generator=torch.Generator().manual_seed(0))
    assert contexts.shape[0] == 6 and 3 <= contexts.shape[1] <= 5 and contexts.shape[2] == 2
    assert legs.tolist() == [0] * 6  # task 1 has none yet: left out
    store.add(1, torch.full((2, 5, 2), 9.0), "HR")
    contexts, legs = store.sample(2)
    assert legs.tolist() == [0, 0, 3, 3] and (contexts[2:] == 9.0).all()


def test_the_store_keeps_every_collection_without_a_capacity():
    store = AdaptationContexts(num_tasks=1)
    for k in range(5):
        store.add(0, torch.full((4, 6, 3), float(k)), "FR")
    assert len(store) == 20 and sorted({float(c[0, 0]) for c in store.contexts[0]}) == [0, 1, 2, 3, 4]


def test_the_store_round_trips_through_its_state_dict():
    store = AdaptationContexts(num_tasks=3, capacity=5)
    store.add(0, torch.randn(2, 4, 3), "FR")
    store.add(2, torch.randn(3, 4, 3), "HR")
    copy = AdaptationContexts(num_tasks=3, capacity=5)
    copy.load_state_dict(store.state_dict())
    assert len(copy) == 5 and copy.legs == store.legs and copy.contexts[1] == []
    assert all(torch.equal(a, b) for a, b in zip(copy.contexts[2], store.contexts[2]))


def test_each_sampled_context_is_a_subset_of_one_stored_context_without_repeats():
    store = AdaptationContexts(num_tasks=2)
    steps = torch.arange(10.0)[:, None]  # row t of a context holds t, its context's id apart
    store.add(0, torch.stack([torch.cat([steps, torch.full_like(steps, c)], 1) for c in range(3)]), "FL")
    store.add(1, torch.stack([torch.cat([steps, torch.full_like(steps, 10 + c)], 1) for c in range(3)]), "HL")
    sizes = set()
    for seed in range(20):
        contexts, legs = store.sample(4, generator=torch.Generator().manual_seed(seed))
        sizes.add(contexts.shape[1])
        for context, leg in zip(contexts, legs.tolist()):
            assert context[:, 1].unique().numel() == 1  # one stored context per sample
            assert (context[:, 1] >= 10).all() == (leg == 2)  # with its own task's label
            assert context[:, 0].unique().numel() == context.shape[0]  # no row drawn twice
    assert min(sizes) >= 5 and max(sizes) <= 10 and len(sizes) > 2  # between half and all rows


def test_the_recognizer_reads_the_adaptation_contexts_and_trains_the_encoder_through_them():
    torch.manual_seed(0)
    agent = Agent(SMALL)
    loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                       recognizer=agent.recognizer, recognizer_trains_encoder=True)
    batch, context, legs = _batch(), torch.randn(2, 6, transition_dim()), torch.tensor([0, 1])
    extra = torch.randn(4, 10, transition_dim())
    torch.manual_seed(1)
    a = loss(batch, context, legs, recognizer_context=extra, recognizer_legs=torch.tensor([0, 0, 1, 1]))
    torch.manual_seed(1)
    b = loss(batch, context, legs, recognizer_context=extra, recognizer_legs=torch.tensor([2, 2, 3, 3]))
    assert not torch.isclose(a["loss_recognizer"], b["loss_recognizer"])  # their labels, not the tasks'
    torch.manual_seed(1)
    assert torch.isclose(a["loss_qvalue"], b["loss_qvalue"])  # the critic's z is the tasks' own
    agent.zero_grad()
    a["loss_recognizer"].backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.encoder.parameters())


def test_a_micro_run_collects_adaptation_contexts_and_trains_on_them(tmp_path, monkeypatch):
    from pipeline.cli import parse_config
    from pipeline.evaluation import diagnostics

    calls = []
    real = diagnostics.adaptation_contexts

    def counting(*args, **kwargs):
        calls.append(kwargs["seed"])
        return real(*args, **kwargs)

    module = recipe_module("meta_sac")
    monkeypatch.setattr(module, "adaptation_contexts", counting)
    argv = [*MICRO, "--runs-dir", str(tmp_path), "--recognizer-contexts", "adaptation",
            "--adaptation-contexts-every", "1", "--adaptation-contexts-per-task", "2",
            "--adaptation-contexts-where", "learner"]
    out = module.main(parse_config(module.Config, module.PRESETS, argv))
    assert calls == [50_000, 50_100]  # one collection per round, fresh seeds each time
    assert out["results"]["wall_s"]["adaptation_contexts"] > 0 and out["updates"] == 4


def test_collected_contexts_need_a_robot_per_task_and_runs_without_a_context_ignore_them(tmp_path):
    from pipeline.cli import parse_config

    meta, part = recipe_module("meta_sac"), recipe_module("part_sac")
    argv = ["--preset", "smoke", "--task-sampling", "random"]
    with pytest.raises(ConfigError, match="recognizer_contexts both needs a robot per task"):
        meta.main(parse_config(meta.Config, meta.PRESETS, argv))
    with pytest.raises(ConfigError, match="unknown recognizer_contexts 'all'; valid choices: buffer, adapt"):
        part.main(parse_config(part.Config, part.PRESETS, [*argv, "--recognizer-contexts", "all"]))
    # part_sac keeps the default (both) but has no recognizer: it collects no contexts.
    out = part.main(parse_config(part.Config, part.PRESETS, [*MICRO, "--runs-dir", str(tmp_path)]))
    config = json.loads((Path(out["run_dir"]) / "config.json").read_text())
    assert config["recognizer_contexts"] == "both" and not config["use_context"]
    assert not out["results"]["wall_s"].get("adaptation_contexts")


def test_a_micro_run_collects_adaptation_contexts_in_the_background_and_keeps_them(tmp_path):
    from pipeline.cli import parse_config
    from pipeline.learn.checkpoint import load_checkpoint

    module = recipe_module("meta_sac")
    argv = [*MICRO, "--runs-dir", str(tmp_path), "--recognizer-contexts", "adaptation",
            "--adaptation-contexts-every", "1", "--adaptation-contexts-per-task", "2"]
    out = module.main(parse_config(module.Config, module.PRESETS, argv))
    assert "adaptation_contexts_wait" in out["results"]["wall_s"] and out["updates"] == 4
    state = load_checkpoint(str(Path(out["run_dir"]) / "checkpoints" / "last.pt"))
    kept = state["recognizer_contexts"]["contexts"]
    # two collections (rounds 0 and 1), two contexts per task each, all in the store by the end
    assert all(c is not None and c.shape[0] == 4 for c in kept)
