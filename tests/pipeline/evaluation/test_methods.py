"""The method registry: recipes register themselves; a method registered anywhere joins every table."""

from dataclasses import dataclass

import pytest

from pipeline.evaluation import methods
from pipeline.evaluation.methods import Method, method_color, method_order, register


@dataclass
class _FakeConfig:  # a recipe's config, as far as the registry reads it
    recipe: str = "fake_like"
    method: str = "Ref+Fake"
    loss: str = "meta_sac"


@pytest.fixture
def registry(monkeypatch):
    methods.methods()  # discover recipes/ first, then work on a copy
    monkeypatch.setattr(methods, "_REGISTERED", dict(methods._REGISTERED))


def test_a_method_registered_from_a_test_file_joins_the_order_and_the_colours(registry):
    fake = register(Method.of(_FakeConfig, color="olive", order=1.5))
    assert (fake.residual, fake.loss) == ("joint", "meta_sac")  # read from the config, not restated
    assert method_order(["Ref+Fake", "Ref+FullSAC", "Ref+MetaRL", "Ref-Only"]) == [
        "Ref-Only", "Ref+MetaRL", "Ref+Fake", "Ref+FullSAC"]
    assert method_color("Ref+Fake") == "olive" and "fake_like" in methods.recipe_names()


def test_registering_the_same_method_twice_is_a_no_op_and_a_clash_is_an_error(registry):
    register(Method.of(_FakeConfig, color="olive", order=1.5))
    register(Method.of(_FakeConfig, color="olive", order=1.5))  # python recipes/x.py, then discovery
    with pytest.raises(ValueError, match="recipe 'fake_like' registers two methods"):
        register(Method.of(_FakeConfig, color="red", order=1.5))
    with pytest.raises(ValueError, match="method label 'Ref\\+MetaRL' is taken by recipe 'meta_sac'"):
        register(Method("other", "Ref+MetaRL", "joint", None, "red", 20))


def test_a_label_outside_the_registry_follows_the_registered_ones():
    assert method_order(["zzz", "Ref-Only"]) == ["Ref-Only", "zzz"]


def test_a_method_registered_from_a_test_file_trains_compares_and_rolls_out(registry, micro_runs, tmp_path):
    """A new model-free method is its config (and registration) alone: meta-SAC's main trains
    it, compare tables, colours and times it, and rollout --policy runs its checkpoint."""
    import dataclasses
    import json
    from pathlib import Path

    from pipeline import rollout
    from pipeline.cli import parse_config
    from pipeline.evaluation.compare import compare
    from recipes import meta_sac
    from tests.conftest import MICRO

    @dataclasses.dataclass
    class Config(meta_sac.Config):
        recipe: str = "test_method"
        method: str = "Ref+TestMethod"
        use_context: bool = False

    register(Method.of(Config, color="olive", order=1.7))
    cfg = parse_config(Config, meta_sac.PRESETS, [*MICRO, "--runs-dir", str(tmp_path), "--run-name", "mine"])
    run = meta_sac.main(cfg)
    baseline = micro_runs.get("ref_only")
    result = compare([baseline["run_dir"], run["run_dir"]], str(tmp_path / "cmp"), inference_calls=3)
    assert set(result["methods"]) == {"Ref-Only", "Ref+TestMethod"}
    assert result["inference"]["Ref+TestMethod"]["step"] == "RAG + actor"
    assert method_color("Ref+TestMethod") == "olive"
    out = tmp_path / "roll"
    ckpt = str(Path(run["run_dir"]) / "checkpoints" / "last.pt")
    argv = ["--policy", ckpt, "--stuck", "HL_knee=2.1", "--seconds", "0.5", "--out", str(out)]
    assert rollout.main(argv) == 0
    assert json.loads((out / "metrics.json").read_text())["policy"] == "Ref+TestMethod"
