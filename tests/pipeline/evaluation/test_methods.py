"""The method registry: recipes register themselves; a method registered anywhere joins every table."""

from dataclasses import dataclass

import pytest

from pipeline.evaluation import methods
from pipeline.evaluation.methods import Method, method_color, method_order, register


@dataclass
class _TD3Config:  # a recipe's config, as far as the registry reads it
    recipe: str = "td3_like"
    method: str = "Ref+TD3"
    loss: str = "meta_sac"


@pytest.fixture
def registry(monkeypatch):
    methods.methods()  # discover recipes/ first, then work on a copy
    monkeypatch.setattr(methods, "_REGISTERED", dict(methods._REGISTERED))


def test_a_method_registered_from_a_test_file_joins_the_order_and_the_colours(registry):
    td3 = register(Method.of(_TD3Config, color="olive", order=1.5))
    assert (td3.residual, td3.loss) == ("joint", "meta_sac")  # read from the config, not restated
    assert method_order(["Ref+TD3", "Ref+FullSAC", "Ref+MetaRL", "Ref-Only"]) == [
        "Ref-Only", "Ref+MetaRL", "Ref+TD3", "Ref+FullSAC"]
    assert method_color("Ref+TD3") == "olive" and "td3_like" in methods.recipe_names()


def test_registering_the_same_method_twice_is_a_no_op_and_a_clash_is_an_error(registry):
    register(Method.of(_TD3Config, color="olive", order=1.5))
    register(Method.of(_TD3Config, color="olive", order=1.5))  # python recipes/x.py, then discovery
    with pytest.raises(ValueError, match="recipe 'td3_like' registers two methods"):
        register(Method.of(_TD3Config, color="red", order=1.5))
    with pytest.raises(ValueError, match="method label 'Ref\\+MetaRL' is taken by recipe 'meta_sac'"):
        register(Method("other", "Ref+MetaRL", "joint", None, "red", 20))


def test_a_label_outside_the_registry_follows_the_registered_ones():
    assert method_order(["zzz", "Ref-Only"]) == ["Ref-Only", "zzz"]
