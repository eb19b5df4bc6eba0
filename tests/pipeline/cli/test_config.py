"""parse_config: presets first, then the experiment's adjustment of its preset, then the flags."""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.cli import parse_config


@dataclass
class _Config:
    preset: str = "quick"
    experiment: str = "forward"
    updates_per_round: int = 40
    batch_size: int = 128


PRESETS = {"smoke": dict(updates_per_round=2, batch_size=16), "quick": {}}
EXPERIMENTS = {"diagonal": {"quick": dict(updates_per_round=80)}}


def _parse(*argv: str) -> _Config:
    return parse_config(_Config, PRESETS, list(argv), experiment_presets=EXPERIMENTS)


def test_the_experiment_adjusts_only_its_own_preset():
    assert _parse().updates_per_round == 40
    assert _parse("--experiment", "diagonal").updates_per_round == 80
    assert _parse("--experiment=diagonal").updates_per_round == 80
    assert _parse("--preset", "smoke", "--experiment", "diagonal").updates_per_round == 2
    assert _parse("--experiment", "diagonal").batch_size == 128  # the rest stays the preset's


def test_a_flag_overrides_the_experiment_adjustment_in_either_order():
    assert _parse("--experiment", "diagonal", "--updates-per-round", "5").updates_per_round == 5
    assert _parse("--updates-per-round", "5", "--experiment", "diagonal").updates_per_round == 5


def test_recipes_of_the_meta_sac_family_give_the_diagonal_quick_run_twice_the_steps():
    from recipes import full_sac, meta_sac

    assert meta_sac.parse([]).updates_per_round == 40
    assert meta_sac.parse(["--experiment", "diagonal"]).updates_per_round == 80
    assert meta_sac.parse(["--experiment", "diagonal"], full_sac.Config).updates_per_round == 80
    assert meta_sac.parse(["--preset", "paper", "--experiment", "diagonal"]).updates_per_round == 400
