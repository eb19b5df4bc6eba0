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
