"""Baseline and ablation recipes: their configs and the comparison harness on micro runs (fast tier);
each variant's smoke preset end to end and ``compare --train`` (slow tier)."""

import dataclasses
import importlib
import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from tests.conftest import run_cli

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
meta = importlib.import_module("recipes.meta_sac")
VARIANTS = {"part_sac": "Ref+PartSAC", "full_sac": "Ref+FullSAC", "redq": "REDQ",
            "noref_meta_sac": "NoRef+MetaRL", "foothold_meta_sac": "Foothold+MetaRL",
            "redq_train_tasks": "REDQ-train", "redq_noref": "REDQ-NoRef", "meta_redq": "Ref+MetaREDQ"}


RECIPES = sorted(p.stem for p in (ROOT / "recipes").glob("*.py") if not p.stem.startswith("_"))


def _variant(name):
    return importlib.import_module(f"recipes.{name}")


_load = _variant


def test_every_recipe_registers_its_own_method_and_the_registry_finds_it():
    from pipeline.envs.stack import RESIDUALS
    from pipeline.evaluation.methods import by_recipe, recipe_names
    from pipeline.learn.algorithms import algorithms
    from pipeline.learn.run_setup import RunConfig

    assert sorted(recipe_names()) == RECIPES  # discovered from recipes/, no list kept by hand
    for recipe in RECIPES:
        module, method = _load(recipe), by_recipe()[recipe]
        assert module.METHOD == method and module.Config().method == method.label, recipe
        assert method.residual in RESIDUALS and (method.loss is None or method.loss in algorithms()), recipe
        assert hasattr(module, "PRESETS") and hasattr(module, "main"), recipe
        assert issubclass(module.Config, RunConfig), recipe  # the common fields have one home
    assert recipe_names()[:2] == ("ref_only", "meta_sac")  # the order of every table


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("variants")
    out = {}
    for name in VARIANTS:
        argv = ["--preset", "smoke", "--runs-dir", str(tmp), "--run-name", name]
        cfg = meta.parse(argv, _variant(name).Config)
        out[name] = meta.main(cfg)
    ref = importlib.import_module("recipes.ref_only")
    out["ref_only"] = ref.main(ref.parse(["--preset", "smoke", "--runs-dir", str(tmp), "--run-name", "ref"]))
    return out


@pytest.fixture(scope="module")
def micro(micro_runs):
    """Micro runs of Ref-Only, Ref+MetaRL (context, recognizer) and Ref+PartSAC (neither)."""
    return {name: micro_runs.get(name) for name in ("ref_only", "meta_sac", "part_sac")}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(VARIANTS))
def test_variant_smoke_run_reports_its_method_on_every_task(runs, name):
    results = json.loads((Path(runs[name]["run_dir"]) / "results.json").read_text())
    assert results["method"] == VARIANTS[name]
    cells = {(r["split"], r["task"], r["case"]) for r in results["records"] if r["method"] == VARIANTS[name]}
    assert len(cells) == 16 + 8  # 8 forward tasks x Fig. 3's 2 cases, 4 training tasks x 2 validation cases
    assert (Path(runs[name]["run_dir"]) / "checkpoints" / "last.pt").is_file()
    assert runs[name]["updates"] > 0


@pytest.mark.parametrize("name", list(VARIANTS))
def test_each_variants_help_describes_its_own_method(name, monkeypatch, capsys):
    module = _variant(name)
    code, out, _ = run_cli(lambda: module.cli(module.Config), ["--help"], monkeypatch, capsys)
    assert code == 0 and VARIANTS[name] in out.split("options:")[0]
    assert "meta-SAC with a context encoder, recognizer and online" not in out


def test_variants_differ_in_what_they_claim():
    configs = {n: dataclasses.asdict(meta.parse(["--preset", "smoke"], _variant(n).Config)) for n in VARIANTS}
    assert configs["full_sac"]["train_tasks"] == "all" and configs["part_sac"]["train_tasks"] == "train"
    assert not configs["redq"]["use_context"] and configs["redq"]["loss"] == "redq"
    assert configs["noref_meta_sac"]["residual"] == "standing"
    assert configs["foothold_meta_sac"]["residual"] == "foothold"
    redq_train, redq_noref, meta_redq = (configs[n] for n in ("redq_train_tasks", "redq_noref", "meta_redq"))
    assert redq_train["train_tasks"] == "train" and redq_train["loss"] == "redq"
    assert redq_noref["residual"] == "standing" and redq_noref["train_tasks"] == "all"
    assert meta_redq["loss"] == "meta_sac" and meta_redq["critic"] == "ensemble_v"
    assert meta_redq["use_context"]
    assert meta_redq["train_tasks"] == "train"
    assert (meta_redq["num_critics"], meta_redq["critic_subset"]) == (10, 2)
    base = dataclasses.asdict(meta.parse(["--preset", "smoke"]))
    for name, config in configs.items():  # each variant is meta-SAC but for what it claims
        changed = {k for k in base if config[k] != base[k]} - {"recipe", "method"}
        assert changed, name
        assert changed <= {"train_tasks", "use_context", "loss", "critic", "residual", "num_critics",
                           "critic_subset", "task_sampling", "residual_bound"}, (name, changed)


def test_a_method_without_selection_module_predicts_and_draws_no_recognizer(micro):
    no_ctx = json.loads((Path(micro["part_sac"]["run_dir"]) / "results.json").read_text())
    assert no_ctx["recognizer"]["accuracy"] is None  # no selection module: nothing predicted
    assert not (Path(micro["part_sac"]["run_dir"]) / "recognizer_confusion.png").exists()  # nor drawn
    with_ctx = json.loads((Path(micro["meta_sac"]["run_dir"]) / "results.json").read_text())
    assert with_ctx["recognizer"]["accuracy"] is not None
    assert (Path(micro["meta_sac"]["run_dir"]) / "recognizer_confusion.png").is_file()


class _Built(Exception):
    pass


def test_redq_on_the_training_tasks_never_samples_a_test_task(monkeypatch, tmp_path):
    """The env the recipe builds gets the 4 training tasks only, and its resets draw from them."""
    from pipeline.envs.stack import env_for_share
    from pipeline.learn.tasks import task_splits

    seen = {}

    def spy(share, **kwargs):
        seen["tasks"] = list(kwargs["tasks"])
        seen["env"] = env_for_share(share, **kwargs)
        raise _Built

    monkeypatch.setattr(meta, "env_for_share", spy)
    module = _variant("redq_train_tasks")
    with pytest.raises(_Built):
        meta.main(meta.parse(["--preset", "smoke", "--runs-dir", str(tmp_path)], module.Config))
    train = set(task_splits("forward")["train"])
    assert set(seen["tasks"]) == train
    env, drawn = seen["env"], set()
    for seed in range(12):
        env.set_seed(seed)
        drawn |= {seen["tasks"][int(i)] for i in env.reset()["task_id"].reshape(-1)}
    env.close()
    assert drawn and drawn <= train


def test_redq_trains_the_shared_actor():
    from tensordict import TensorDict

    from pipeline.learn.agent import Agent, AgentConfig
    from pipeline.learn.algorithms.redq import REDQAgentLoss

    torch.manual_seed(0)
    agent = Agent(AgentConfig(actor_hidden=(16,), critic_hidden=(16,), encoder_hidden=(8,),
                              recognizer_hidden=(8,)))
    loss = REDQAgentLoss(actor=agent.actor, qvalue=agent.qvalue, latent_dim=5)
    optim = torch.optim.Adam(loss.parameters(), lr=1e-2)
    before = [p.clone() for p in agent.actor.parameters()]
    t, b = 2, 8
    flags = torch.zeros(t, b, 1, dtype=torch.bool)
    def obs():
        return {"observation": torch.randn(t, b, 37), "observation_actor": torch.randn(t, b, 37)}

    batch = TensorDict({**obs(), "action": 0.1 * torch.randn(t, b, 12),
                        "next": {**obs(), "reward": torch.randn(t, b, 1), "done": flags,
                                 "terminated": flags}},
                       [t, b])
    out = loss(batch, None, None)
    optim.zero_grad()
    (out["loss_qvalue"] + out["loss_actor"] + out["loss_alpha"]).backward()
    optim.step()
    assert any(not torch.equal(a, b) for a, b in zip(before, agent.actor.parameters()))
    fresh = REDQAgentLoss(actor=agent.actor, qvalue=agent.qvalue, latent_dim=5)
    fresh.load_state_dict(loss.state_dict())  # a resumed run: the trained loss's keys, strictly


@pytest.mark.parametrize("recipe", ["redq", "redq_train_tasks", "redq_noref"])
def test_redq_recipes_build_the_ensemble_their_config_records(recipe):
    """config.json is what ran: the REDQ loss takes its 10 critics and 2-subset from the config."""
    import importlib

    from pipeline.learn.agent import Agent, AgentConfig
    from pipeline.learn.algorithms import make_algorithm
    from pipeline.learn.validation import ConfigError, validate_config

    cfg = importlib.import_module(f"recipes.{recipe}").Config()
    assert (cfg.num_critics, cfg.critic_subset) == (10, 2)
    agent = Agent(AgentConfig(actor_hidden=(16,), critic_hidden=(16,), encoder_hidden=(8,),
                              recognizer_hidden=(8,)))
    redq = make_algorithm(cfg, agent).loss.redq
    assert (redq.num_qvalue_nets, redq.sub_sample_len) == (10, 2)
    cfg.critic_subset = 11
    with pytest.raises(ConfigError, match="critic-subset 11 is more than num-critics 10"):
        validate_config(cfg)


def test_compare_builds_json_and_every_plot(micro, tmp_path, monkeypatch):
    from pipeline.evaluation.compare import compare
    from pipeline.evaluation.figures import FIGURES

    def extra(comparison, out_dir):  # a figure added as README's "How to add a figure" says
        methods = ",".join(comparison.result["methods"])
        (Path(out_dir) / "extra.png").write_bytes(f"drawn for {methods}".encode())
        return "extra.png"

    monkeypatch.setitem(FIGURES, "extra", extra)
    dirs = [micro[name]["run_dir"] for name in ("ref_only", "part_sac", "meta_sac")]
    result = compare(dirs, str(tmp_path / "cmp"), inference_calls=3)
    files = [importlib.import_module(draw.__module__).FILE for key, draw in FIGURES.items() if key != "extra"]
    assert (tmp_path / "cmp" / "extra.png").read_bytes().startswith(b"drawn for Ref-Only")
    assert set(files) >= {"fig3_bars.png", "fig4_learning.png", "fig6_boxes.png"}
    for name in ("comparison.json", "summary.md", "inference.md", "costs.md", *files):  # every figure
        assert (tmp_path / "cmp" / name).is_file(), name
    summary = (tmp_path / "cmp" / "summary.md").read_text()
    part = result["summary"]["Ref+PartSAC"]["test"]
    assert "| Ref+PartSAC | 1 | 1 | " in summary and f"{part['MELV_mean_of_medians']:.3f}" in summary
    assert result["eval_seeds"]["Ref+PartSAC"] == [1]  # smoke: one evaluation seed, and it says so
    assert list(part["MELV_per_run"]) == [Path(micro["part_sac"]["run_dir"]).name]
    assert set(result["methods"]) == {"Ref-Only", "Ref+PartSAC", "Ref+MetaRL"}
    rec = next(r for r in result["records"] if r["method"] == "Ref+PartSAC" and r["task"] == "HL_knee")
    assert rec["seeds"] == 1 and rec["MELV_min"] <= rec["MELV"] <= rec["MELV_max"]
    # The table's number is the run's own: one seed, so the median is that run's test mean.
    run = json.loads((Path(micro["part_sac"]["run_dir"]) / "results.json").read_text())
    assert part["MELV_mean_of_medians"] == pytest.approx(run["summary"]["test/Ref+PartSAC"]["MELV"])
    assert result["missing"] == {} and set(result["inference"]) == set(result["methods"])
    # The validation split: its own column in the table and in the intervals, its cells apart.
    assert "validation MELV" in summary.splitlines()[0]
    valid = result["summary"]["Ref+PartSAC"]["validation"]
    assert valid["cells"] == 8 and f"{valid['MELV_mean_of_medians']:.3f}" in summary
    assert result["validation"]["cases"].keys() == {"val_a", "val_b"}
    stats = result["reliable"]["splits"]
    assert set(stats) == {"train", "test", "validation"}
    assert "Ref+PartSAC" in stats["validation"]["aggregates"]
    assert "validation IQM" in (tmp_path / "cmp" / "reliable.md").read_text()


def test_compare_reports_a_method_missing_a_task(micro, tmp_path, capsys):
    from pipeline import compare

    broken = tmp_path / "broken"
    broken.mkdir()
    src = Path(micro["meta_sac"]["run_dir"])
    (broken / "config.json").write_text((src / "config.json").read_text())
    results = json.loads((src / "results.json").read_text())
    results["records"] = [r for r in results["records"]
                          if not (r["task"] == "HR_knee" and r["method"] == "Ref+MetaRL")]
    (broken / "results.json").write_text(json.dumps(results))
    code = compare.main(["--runs", micro["ref_only"]["run_dir"], str(broken), "--out", str(tmp_path / "cmp"),
                         "--inference-calls", "2"])
    assert code == 0
    assert "MISSING for Ref+MetaRL: test/HR_knee/one, test/HR_knee/two" in capsys.readouterr().out
    missing = json.loads((tmp_path / "cmp" / "comparison.json").read_text())["missing"]
    assert missing == {"Ref+MetaRL": ["test/HR_knee/one", "test/HR_knee/two"]}


def test_compare_refuses_runs_of_two_settings_in_one_line_unless_allowed(micro, tmp_path, capsys):
    from pipeline import compare

    other = tmp_path / "other_adam"
    other.mkdir()
    src = Path(micro["part_sac"]["run_dir"])
    config = json.loads((src / "config.json").read_text())
    (other / "config.json").write_text(json.dumps({**config, "adam": "default"}))
    (other / "results.json").write_text((src / "results.json").read_text())
    dirs = [micro["meta_sac"]["run_dir"], str(other)]
    assert compare.main(["--runs", *dirs, "--out", str(tmp_path / "cmp"), "--inference-calls", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "adam (" in err[0] and "other_adam: 'default'" in err[0], err
    assert not (tmp_path / "cmp").exists()  # nothing half-written
    assert compare.main(["--runs", *dirs, "--out", str(tmp_path / "cmp"), "--inference-calls", "2",
                         "--allow-mixed", "adam"]) == 0
    assert "Mixed setting, allowed by --allow-mixed adam:" in (tmp_path / "cmp" / "summary.md").read_text()


def test_paths_written_into_results_are_relative_to_the_project():
    from pipeline.evaluation.records import project_relative

    inside = str(ROOT / "runs" / "comparison" / "x")
    assert project_relative(inside) == os.path.join("runs", "comparison", "x")
    assert project_relative("runs/comparison/x") == os.path.join("runs", "comparison", "x")
    committed = json.loads((ROOT / "results" / "comparison-quick" / "comparison.json").read_text())
    assert not any(os.path.isabs(d) for d in committed["run_dirs"])


def test_compare_rejects_a_folder_that_is_not_a_run(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pipeline.compare", "--runs", str(tmp_path), "--out",
                           str(tmp_path / "o")], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "has no config.json" in proc.stderr and "Traceback" not in proc.stderr


BAD_FIELDS = [
    (["--total-frames", "abc"], "argument --total-frames: invalid int value: 'abc'"),
    (["--no-such-flag"], "unrecognized arguments: --no-such-flag"),
    (["--speed", "nan"], "speed 'nan' is not a finite number"),
]


@pytest.mark.parametrize("args, expected", BAD_FIELDS)
def test_bad_field_values_get_one_error_line(tmp_path, args, expected, monkeypatch, capsys):
    argv = ["--preset", "smoke", "--runs-dir", str(tmp_path / "runs"), *args]
    code, _, err = run_cli(_variant("part_sac").cli, argv, monkeypatch, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and expected in lines[0].lower(), err
    assert not (tmp_path / "runs").exists()


def test_a_bad_field_by_subprocess_exits_2_with_one_line(tmp_path):
    """The one subprocess of the variant entry points: the real exit code, no traceback."""
    proc = subprocess.run([sys.executable, str(ROOT / "recipes" / "part_sac.py"), "--preset", "smoke",
                           "--runs-dir", str(tmp_path / "runs"), "--total-frames", "-5"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "total-frames -5 is out of range; valid: more than 0" in lines[0]
    assert not (tmp_path / "runs").exists()


NUMERIC_CASES = [
    (["--residual-bound", "0"], "residual-bound 0.0 is out of range; valid: more than 0"),
    (["--batch-size", "0"], "batch-size 0 is out of range; valid: more than 0"),
    (["--eval-seconds", "-3"], "eval-seconds -3.0 is out of range; valid: more than 0"),
    (["--checkpoint-every", "0"], "checkpoint-every 0 is out of range; valid: more than 0"),
    (["--seed", "-1"], "seed -1 is out of range; valid: at least 0"),
    (["--gamma", "1.5"], "gamma 1.5 is out of range; valid: more than 0, at most 1"),
    (["--actor-hidden", "64", "0"], "actor-hidden (64, 0) is out of range; valid: more than 0"),
]


@pytest.mark.parametrize("recipe, args, expected", [
    (recipe, args, expected) for recipe in RECIPES for args, expected in NUMERIC_CASES
    if hasattr(importlib.import_module(f"recipes.{recipe}").Config, args[0][2:].replace("-", "_"))])
def test_numeric_fields_are_checked_before_anything_is_written(recipe, args, expected, tmp_path):
    from pipeline.cli import parse_config
    from pipeline.learn.validation import ConfigError

    module = _load(recipe)
    argv = ["--preset", "smoke", "--runs-dir", str(tmp_path), *args]
    cfg = parse_config(module.Config, module.PRESETS, argv)
    with pytest.raises(ConfigError, match=re.escape(expected)):
        module.main(cfg)
    assert not any(tmp_path.iterdir())  # no run folder


def test_every_numeric_field_of_every_recipe_declares_its_range():
    from pipeline.learn.validation import field_range, numeric_fields

    for recipe in RECIPES:
        config = _load(recipe).Config
        missing = [f for f in numeric_fields(config) if field_range(config, f) is None]
        assert not missing, f"{recipe}: numeric fields declared without ranged(...): {missing}"
        assert numeric_fields(config), recipe


def test_a_field_without_a_range_is_one_line_naming_the_fix():
    from dataclasses import dataclass

    from pipeline.learn.validation import POSITIVE, ConfigError, check_numbers, ranged

    @dataclass
    class Base:
        frames: int = ranged(10, POSITIVE)

    @dataclass
    class Variant(Base):
        frames: int = 20  # redeclared: keeps the base's range
        extra: float = 1.0

    with pytest.raises(ConfigError, match="config field extra has no range; declare it as extra = ranged"):
        check_numbers(Variant())
    with pytest.raises(ConfigError, match="frames -1 is out of range; valid: more than 0"):
        check_numbers(Base(frames=-1))


def test_table_v_times_a_run_without_checkpoint_on_untrained_networks_of_its_sizes(micro, tmp_path):
    import shutil

    from pipeline.evaluation.compare import compare

    bare = tmp_path / "bare"
    shutil.copytree(micro["part_sac"]["run_dir"], bare, ignore=shutil.ignore_patterns("checkpoints"))
    result = compare([micro["ref_only"]["run_dir"], str(bare)], str(tmp_path / "cmp"), inference_calls=2)
    assert result["inference"]["Ref+PartSAC"]["median_ms"] > 0
    assert result["inference"]["Ref-Only"]["median_ms"] > 0
    assert "RAG + actor (untrained, the run's sizes)" in (tmp_path / "cmp" / "inference.md").read_text()


@pytest.mark.slow
def test_compare_train_resumes_a_killed_run_from_its_checkpoint(runs, tmp_path):
    import shutil

    from pipeline.evaluation.compare import job_command

    name = "part_sac__smoke__seed0"
    keep_checkpoint = shutil.ignore_patterns("results.json")
    shutil.copytree(runs["part_sac"]["run_dir"], tmp_path / name, ignore=keep_checkpoint)
    cmd = job_command("part_sac", 0, "smoke", str(tmp_path), [], threads=1)
    assert cmd[cmd.index("--resume") + 1] == str(tmp_path / name / "checkpoints" / "last.pt")
    assert cmd[cmd.index("--torch-threads") + 1] == "1"
    assert "--resume" not in job_command("part_sac", 1, "smoke", str(tmp_path), [])
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads((tmp_path / name / "results.json").read_text())
    assert result["method"] == "Ref+PartSAC"


@pytest.mark.slow
def test_compare_train_runs_each_recipe_then_compares(tmp_path):
    argv = [sys.executable, "-m", "pipeline.compare", "--train", "--recipes", "ref_only", "part_sac",
            "--seeds", "0", "--preset", "smoke", "--parallel", "2", "--runs-dir", str(tmp_path / "runs"),
            "--out", str(tmp_path / "cmp"), "--inference-calls", "2"]
    proc = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    runs = {"Ref-Only": ["ref_only__smoke__seed0"], "Ref+PartSAC": ["part_sac__smoke__seed0"]}
    assert result["runs"] == runs
    config = json.loads((tmp_path / "runs" / "part_sac__smoke__seed0" / "config.json").read_text())
    assert config["torch_threads"] == max(1, min(2, os.cpu_count() // 2))  # two runs share the cores
    again = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and "started" not in again.stderr + again.stdout  # all finished: skipped


@pytest.mark.slow
def test_compare_train_on_lite3_passes_the_robot_to_every_recipe(tmp_path, lite3_urdf):
    """Skipped (by the fixture) when the Lite3 URDF is absent; the URDF is never copied."""
    argv = [sys.executable, "-m", "pipeline.compare", "--train", "--recipes", "ref_only", "meta_redq",
            "--seeds", "0", "--preset", "smoke", "--parallel", "1", "--runs-dir", str(tmp_path / "runs"),
            "--out", str(tmp_path / "cmp"), "--inference-calls", "2",
            "--robot", "lite3", "--urdf", lite3_urdf]
    proc = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for run in ("ref_only__smoke__seed0", "meta_redq__smoke__seed0"):
        assert json.loads((tmp_path / "runs" / run / "config.json").read_text())["robot"] == "lite3"
    result = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert set(result["runs"]) == {"Ref-Only", "Ref+MetaREDQ"}
