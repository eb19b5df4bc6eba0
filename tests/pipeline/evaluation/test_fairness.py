"""One setting per comparison: runs may differ where their methods do, nowhere else."""

import dataclasses

import pytest

from pipeline.evaluation.fairness import check_one_setting, mixed_fields
from pipeline.world.errors import BadInput
from tests.conftest import recipe_module


def _run(recipe: str, name: str, commit: str | None = "abc", **changes) -> dict:
    config = {**dataclasses.asdict(recipe_module(recipe).Config()), **changes}
    return {"name": name, "config": config, "results": {"commit": commit}}


def test_a_variant_may_differ_in_the_fields_it_declares_and_seeds_may_differ():
    runs = [_run("meta_sac", "meta0"), _run("meta_sac", "meta1", seed=1), _run("part_sac", "part0"),
            _run("redq", "redq0", seed=2)]
    assert mixed_fields(runs) == {}  # use_context, task_sampling, loss, num_critics: their methods


def test_a_shared_setting_that_differs_is_one_line_naming_the_field_and_the_runs():
    runs = [_run("meta_sac", "meta0", collector="sync", adam="default"), _run("part_sac", "part0")]
    with pytest.raises(BadInput) as err:
        check_one_setting(runs)
    message = str(err.value)
    assert "\n" not in message and "adam (meta0: 'default', part0: 'fused')" in message
    assert "collector (meta0: 'sync', part0: 'multiprocess')" in message
    assert message.endswith("valid: runs made with one setting, or --allow-mixed adam collector")


def test_allow_mixed_overrules_a_field_and_returns_it_for_the_summary():
    runs = [_run("meta_sac", "meta0", collector="sync"), _run("part_sac", "part0")]
    allowed = check_one_setting(runs, ("collector",))
    assert allowed == {"collector": {"meta0": "sync", "part0": "multiprocess"}}


def test_a_critic_form_is_a_method_under_its_own_label_and_never_pooled_under_one():
    arms = [_run("meta_sac", "twin0"),
            _run("meta_sac", "twin_v0", critic="twin_v", method="Ref+MetaRL [twin_v]"),
            _run("part_sac", "ens0", critic="ensemble", num_critics=10, method="Ref+PartSAC [ensemble]"),
            _run("meta_redq", "mredq0", critic="ensemble")]
    assert mixed_fields(arms) == {}
    pooled = [_run("meta_sac", "a"), _run("meta_sac", "b", seed=1, critic="twin_v"),
              _run("meta_redq", "c"), _run("meta_redq", "d", seed=1, num_critics=4)]
    assert mixed_fields(pooled) == {"critic": {"a": "twin", "b": "twin_v"}, "num_critics": {"c": 10, "d": 4}}


def test_runs_of_two_commits_are_mixed():
    runs = [_run("meta_sac", "meta0", commit="abc"), _run("meta_sac", "meta1", commit="def", seed=1)]
    assert mixed_fields(runs) == {"commit": {"meta0": "abc", "meta1": "def"}}


def test_two_bills_of_materials_keep_their_own_fields_but_share_the_common_ones():
    meta, grbal = _run("meta_sac", "meta0"), _run("grbal", "grbal0")
    assert meta["config"]["lr"] != grbal["config"]["lr"] and mixed_fields([meta, grbal]) == {}
    short = _run("grbal", "grbal1", eval_seconds=2.0)
    assert mixed_fields([meta, short]) == {"eval_seconds": {"meta0": 10.0, "grbal1": 2.0}}
    ref = _run("ref_only", "ref", preset="smoke")
    assert set(mixed_fields([meta, ref])) == {"preset"}  # the budget's preset is shared


def test_the_summary_line_of_an_allowed_field_groups_runs_by_value_and_counts_the_common_one():
    from pipeline.evaluation.fairness import describe_mixed

    values = {f"run{i}": "aaa" for i in range(5)} | {"odd1": "bbb", "odd2": "bbb", "odd3": "ccc"}
    line = describe_mixed("commit", values)
    assert line == ("**Mixed setting, allowed by --allow-mixed commit:** 'ccc' in odd3; "
                    "'bbb' in odd1, odd2; 'aaa' in the other 5 runs")
    assert describe_mixed("adam", {"a": "default", "b": "fused"}) == (
        "**Mixed setting, allowed by --allow-mixed adam:** 'default' in a; 'fused' in b")
