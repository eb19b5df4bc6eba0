"""load_policy: every family's checkpoint as one policy (the DT and MPC round trips are in the
slow tier beside their recipes' smoke runs: tests/recipes/test_decision_transformer_recipe.py,
tests/recipes/test_mbrl_recipes.py)."""

from pathlib import Path

import pytest
import torch

from pipeline.evaluation.policies import META_SAC, load_policy
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.checkpoint import CheckpointError


def test_a_meta_sac_family_checkpoint_loads_with_its_weights_and_acts_as_its_method(micro_runs):
    run = micro_runs.get("part_sac")
    ckpt = Path(run["run_dir"]) / "checkpoints" / "last.pt"
    policy = load_policy(str(ckpt))
    assert (policy.family, policy.method, policy.not_exportable) == (META_SAC, "Ref+PartSAC", None)
    saved = torch.load(ckpt, weights_only=False)["agent"]
    assert all(torch.equal(v, saved[k]) for k, v in policy.agent.state_dict().items())
    controller = policy.controller(["FL"], policy.spec.eval_env_config())
    assert isinstance(controller, Adaptive) and controller.use_context is False  # z = 0, as trained


def test_a_file_of_no_known_family_is_one_line_naming_the_families(tmp_path):
    path = tmp_path / "other.pt"
    torch.save({"format": "someone-else/1"}, path)
    with pytest.raises(CheckpointError) as err:
        load_policy(str(path))
    message = str(err.value)
    assert "\n" not in message and "'someone-else/1'" in message
    assert all(f in message for f in ("motorstuck/meta-sac/1", "motorstuck/decision-transformer/1",
                                      "motorstuck-mbrl/1"))


def _timed_command(policy):
    from pipeline.world.gait import ReferenceGait

    gait = ReferenceGait(policy.robot)
    updates = []
    step, what = policy.timed_step(lambda: updates.append(1), gait)
    command = step()
    return command, what, len(updates)


@pytest.mark.parametrize("recipe", ["meta_sac", "noref_meta_sac", "foothold_meta_sac",
                                    "decision_transformer", "grbal"])
def test_every_family_times_its_own_step_from_the_recipes_config(recipe):
    """Table V reads each method's step from its policy: the family comes from the recipe's
    declared checkpoint format, the sizes from its config (untrained: no checkpoint)."""
    import dataclasses

    from pipeline.evaluation.methods import by_recipe
    from pipeline.evaluation.policies import DT, MPC, families, untrained_policy

    method = by_recipe()[recipe]
    policy = untrained_policy(dataclasses.asdict(method.config_class()), method.checkpoint_format)
    assert policy.family == families()[method.checkpoint_format].name
    assert policy.family == {"decision_transformer": DT, "grbal": MPC}.get(recipe, META_SAC)
    command, what, rag_updates = _timed_command(policy)
    assert len(command) == 12 and all(abs(float(c)) < 4 for c in command)
    expected = {"meta_sac": "RAG + actor", "noref_meta_sac": "actor",
                "foothold_meta_sac": "RAG feet + actor + IK"}
    if recipe in expected:
        assert what == expected[recipe]
    assert rag_updates == (0 if recipe == "noref_meta_sac" else 1)  # NoRef reads no RAG


def test_ref_only_declares_no_checkpoint_and_every_learner_one_family():
    from pipeline.evaluation.methods import methods
    from pipeline.evaluation.policies import families

    formats = {m.recipe: m.checkpoint_format for m in methods()}
    assert formats.pop("ref_only") is None
    assert set(formats.values()) <= set(families())
    assert formats["fadm"] == formats["rebal"] == formats["grbal"] != formats["meta_sac"]


def test_a_checkpoint_times_the_same_step_as_its_loaded_policy(micro_runs):
    run = micro_runs.get("part_sac")
    policy = load_policy(str(Path(run["run_dir"]) / "checkpoints" / "last.pt"))
    command, what, _ = _timed_command(policy)
    assert what == "RAG + actor" and len(command) == 12
