"""The meta-SAC recipe end to end: the micro run in the fast tier; the smoke preset by subprocess,
resumed and seeded in the slow tier (``-m slow``)."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from pipeline.evaluation.evaluate import eval_metrics
from tests.conftest import MICRO, run_cli

ROOT = Path(__file__).resolve().parents[2]
RECIPE = ROOT / "recipes" / "meta_sac.py"


def _recipe():
    spec = importlib.util.spec_from_file_location("meta_sac_recipe", RECIPE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def _run(tmp_path, name, *extra, preset=("--preset", "smoke")):
    recipe = _recipe()
    cfg = recipe.parse([*preset, "--runs-dir", str(tmp_path), "--run-name", name, *extra])
    return recipe.main(cfg)


def _micro(tmp_path, name, *extra):
    return _run(tmp_path, name, *extra, preset=MICRO)


@pytest.fixture(scope="module")
def smoke_run(micro_runs):
    return micro_runs.get("meta_sac")


def test_smoke_run_writes_results_plots_and_checkpoint(smoke_run):
    run = Path(smoke_run["run_dir"])
    for name in ("config.json", "metrics.csv", "learning_curves.png", "results.json", "fig3_bars.png",
                 "recognizer_confusion.png", "checkpoints/last.pt"):
        assert (run / name).is_file(), name
    results = json.loads((run / "results.json").read_text())
    records = results["records"]
    # every train and test task at both of Fig. 3's cases, the training tasks at both validation
    # cases, both methods
    assert len(records) == (8 * 2 + 4 * 2) * 2
    assert {r["method"] for r in records} == {"Ref-Only", "Ref+MetaRL"}
    assert {r["split"] for r in records} == {"train", "test", "validation"}
    validation = [r for r in records if r["split"] == "validation"]
    assert {(r["task"], r["case"]) for r in validation} == {
        (t, c) for t in ("FL_hip", "FL_knee", "FR_hip", "FR_knee") for c in ("val_a", "val_b")}
    assert results["validation"]["cases"].keys() == {"val_a", "val_b"}
    assert results["cases"].keys() == {"one", "two"}  # Fig. 3's, which its figures read
    assert {"validation/Ref-Only", "validation/Ref+MetaRL"} <= results["summary"].keys()
    assert all(0.0 <= r["MELV"] <= 1.0 and 0.0 <= r["MERP"] <= 1.0 for r in records)
    confusion = results["recognizer"]["confusion"]
    assert sum(map(sum, confusion)) == 24  # one adaptation per Ref+MetaRL episode
    assert smoke_run["frames"] == 160 and smoke_run["updates"] == 4  # (160 - 40 warm-up) / 80 x 2 + 2
    header = (run / "metrics.csv").read_text().splitlines()[0].split(",")
    for name in ("train/loss_qvalue", "train/loss_actor", "task/FL_hip/MELV", "time/collect_s"):
        assert name in header
    assert "eval/validation/Ref+MetaRL/MELV" in eval_metrics(results)  # logged (wandb) with the others


def test_normalized_delta_inputs_are_fitted_from_the_warm_up_data_once(micro_runs, monkeypatch):
    from modules.context_encoder import ContextEncoder

    fits = []
    real = ContextEncoder.fit_normalization

    def counting(self, transitions):
        fits.append(transitions.shape)
        return real(self, transitions)

    monkeypatch.setattr(ContextEncoder, "fit_normalization", counting)
    run = micro_runs.get("meta_sac", "--encoder-inputs", "normalized_delta")
    encoder = torch.load(Path(run["run_dir"]) / "checkpoints" / "last.pt", weights_only=False)["agent"]
    assert bool(encoder["encoder.normalization_fitted"]) and len(fits) == 1  # at the first update only
    assert fits[0][0] <= 160 and not torch.equal(encoder["encoder.input_scale"],
                                                     torch.ones_like(encoder["encoder.input_scale"]))
    from pipeline.deployment.export import PARITY_TOL, export

    config = export(str(Path(run["run_dir"]) / "checkpoints" / "last.pt"), str(Path(run["run_dir"]) / "onnx"))
    assert config["parity_max_abs_diff"]["encoder"] < PARITY_TOL  # the statistics are in the graph


def test_resume_continues_the_counters_and_a_seed_repeats_its_losses(smoke_run, tmp_path):
    part = _micro(tmp_path, "part", "--total-frames", "80")  # an interrupted run: half the rounds
    assert part["rounds"] == 1
    # The same seed makes the same first round and gradient step; another seed does not.
    assert part["first_losses"] == pytest.approx(smoke_run["first_losses"], rel=1e-5)
    other = _micro(tmp_path, "other", "--total-frames", "80", "--seed", "1")
    assert other["first_losses"] != pytest.approx(smoke_run["first_losses"], rel=1e-5)
    resumed = _micro(tmp_path, "resumed", "--resume", str(Path(part["run_dir"]) / "checkpoints/last.pt"))
    for key in ("frames", "rounds", "updates"):
        assert resumed[key] == smoke_run[key], key


@pytest.mark.slow
def test_resume_continues_the_time_totals(tmp_path):
    from pipeline.learn.checkpoint import load_checkpoint, save_checkpoint

    part = _run(tmp_path, "part", "--total-frames", "240")
    path = str(Path(part["run_dir"]) / "checkpoints/last.pt")
    state = load_checkpoint(path)
    # train: the loop's wall time; adaptation_contexts: eq. (17)'s own contexts (the default, both)
    # handed to the background process, and _wait the learner's wait for them
    assert set(state["timer"]) == {"collect", "update", "train", "adaptation_contexts",
                                   "adaptation_contexts_wait"}
    state["timer"] = {"collect": 1000.0, "update": 2000.0}  # marks the totals so they are traceable
    save_checkpoint(path, {k: v for k, v in state.items() if k != "format"})
    resumed = _run(tmp_path, "resumed", "--resume", path)
    wall = resumed["results"]["wall_s"]
    # >=: a resumed smoke run can add less than the 0.1 s the totals are rounded to; a reset reads ~0
    assert 1000.0 <= wall["collect"] < 1100.0 and 2000.0 <= wall["update"] < 2100.0


def test_evaluate_and_rollout_from_the_checkpoint(smoke_run, tmp_path):
    from pipeline import evaluate, rollout

    ckpt = str(Path(smoke_run["run_dir"]) / "checkpoints/last.pt")
    assert evaluate.main(["--checkpoint", ckpt, "--seeds", "0", "--out", str(tmp_path / "eval")]) == 0
    assert (tmp_path / "eval" / "results.json").is_file()
    out = tmp_path / "roll"
    assert rollout.main(["--policy", ckpt, "--stuck", "HL_knee=2.1", "--seconds", "1.5",
                         "--out", str(out)]) == 0
    adaptation = json.loads((out / "metrics.json").read_text())["adaptation"]
    from pipeline.world.faults import reference_leg_avoiding

    # Algorithm 2 ran: the RAG walks on a leg that avoids the one the recognizer named.
    assert adaptation["true_leg"] == "HL" and adaptation["adapt_steps"] == 10
    assert adaptation["reference_leg"] == reference_leg_avoiding([adaptation["predicted_leg"]])
    assert json.loads((out / "metrics.json").read_text())["stuck"] == {"HL_knee": 2.1}


def test_evaluate_and_rollout_with_onset_and_the_online_module(smoke_run, tmp_path, capsys):
    from pipeline import evaluate, rollout

    ckpt = str(Path(smoke_run["run_dir"]) / "checkpoints/last.pt")
    assert evaluate.main(["--checkpoint", ckpt, "--seeds", "0", "--onset", "0.1", "--selection", "online",
                          "--window", "4", "--every", "2", "--out", str(tmp_path / "eval")]) == 0
    results = json.loads((tmp_path / "eval" / "results.json").read_text())
    assert results["onset_seconds"] == 0.1 and results["selection"] == "online"
    assert evaluate.main(["--checkpoint", ckpt, "--onset", "5", "--out", str(tmp_path / "bad")]) == 2
    assert "onset 5.0 s is out of range" in capsys.readouterr().err and not (tmp_path / "bad").exists()
    out = tmp_path / "roll"
    assert rollout.main(["--policy", ckpt, "--stuck", "FL_knee=2.1", "--seconds", "1.5", "--onset", "0.5",
                         "--selection", "online", "--window", "10", "--every", "5", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["onset_step"] == 25 and metrics["adaptation"]["selection"] == "online"
    assert metrics["adaptation"]["readings"][0]["step"] == 10  # the first full window
    assert "after_onset" in metrics


@pytest.mark.slow
def test_recipe_by_subprocess_prints_a_quiet_console_and_names_the_run_folder(tmp_path):
    proc = subprocess.run([sys.executable, str(RECIPE), "--preset", "smoke", "--runs-dir", str(tmp_path),
                           "--run-name", "sub", "--logger", "csv"], capture_output=True, text=True,
                          timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    console = proc.stdout + proc.stderr
    assert "INFO" not in console and "Traceback" not in console and "q=nan" not in console, console
    assert "test: Ref+MetaRL vs Ref-Only MELV" in proc.stdout
    assert f"run folder: {tmp_path / 'sub'}" in proc.stdout
    assert len(proc.stdout.strip().splitlines()) <= 26, proc.stdout  # table and diagnostics, not 39 lines
    assert "selection module on 16 fresh Algorithm-2 contexts" in proc.stdout  # 2 x 2 per training task
    assert proc.stdout.strip().splitlines()[-1].startswith("run folder: ")
    assert "evaluate" in proc.stderr  # the evaluation's own progress bar
    assert (tmp_path / "sub" / "results.json").is_file()


@pytest.mark.parametrize("content,problem", [
    (b"\x80\x02garbage", "truncated or not a torch checkpoint"),
    (None, "not a meta-SAC checkpoint"),
])
def test_bad_checkpoint_is_one_clear_line(tmp_path, content, problem, monkeypatch, capsys):
    path = tmp_path / "bad.pt"
    if content is None:
        torch.save({"hello": 1}, path)
    else:
        path.write_bytes(content)
    runs = tmp_path / "runs"
    argv = ["--preset", "smoke", "--runs-dir", str(runs), "--resume", str(path)]
    code, _, err = run_cli(_recipe().cli, argv, monkeypatch, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and problem in err, err
    assert not runs.exists()


def test_unknown_preset_is_one_clear_line_by_subprocess(tmp_path):
    """The one subprocess of this entry point: the real exit code and stderr, no traceback."""
    proc = subprocess.run([sys.executable, str(RECIPE), "--preset", "huge"], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")]
    assert proc.returncode == 2 and len(lines) == 1 and "invalid choice: 'huge'" in lines[0], proc.stderr
    assert all(name in lines[0] for name in ("smoke", "quick", "paper")), lines[0]
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_prior_reference_fl_collects_the_prior_phase_with_reference_fl(tmp_path, monkeypatch):
    from pipeline.learn import collection

    recipe = _recipe()
    calls = []

    def recording(residual, legs):
        original(residual, legs)
        calls.append(list(residual.reference_legs))  # what the gaits really run

    original = collection.set_reference_legs
    monkeypatch.setattr(collection, "set_reference_legs", recording)
    cfg = recipe.parse(["--preset", "smoke", "--runs-dir", str(tmp_path), "--prior-reference", "FL"])
    out = recipe.main(cfg)
    safe = ["FR", "FR", "FL", "FL"]  # FL_hip, FL_knee, FR_hip, FR_knee: each task's uninjured leg
    assert calls == [["FL"] * 4, safe] * out["rounds"]


def test_prior_reference_fl_needs_the_rag(tmp_path):
    recipe = _recipe()
    cfg = recipe.parse(["--preset", "smoke", "--runs-dir", str(tmp_path), "--prior-reference", "FL",
                        "--residual", "standing"])
    from pipeline.learn.validation import ConfigError

    with pytest.raises(ConfigError, match="prior_reference FL needs the RAG"):
        recipe.main(cfg)
    assert not any(tmp_path.iterdir())  # nothing half-written


@pytest.mark.parametrize("flags, problem", [
    (["--experiment", "stuck7"], "unknown experiment 'stuck7'; valid choices: forward, diagonal, stuck1"),
    (["--terrain", "ice"], "unknown terrain 'ice'; valid choices: flat, rough"),
    (["--onset-fraction", "0.5", "--onset-range", "1", "3"], "onset-range 1.0 3.0 is not LOW HIGH"),
    (["--onset-fraction", "1.5"], "onset-fraction 1.5 is out of range"),
])
def test_bad_experiment_or_terrain_is_one_clear_line(tmp_path, flags, problem, monkeypatch, capsys):
    code, _, err = run_cli(_recipe().cli, ["--preset", "smoke", "--runs-dir", str(tmp_path), *flags],
                           monkeypatch, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and problem in err, err
    assert not any(tmp_path.iterdir())


def test_a_fault_kind_registered_from_a_test_trains_in_a_smoke_run(tmp_path, monkeypatch):
    """A new fault kind is one class plus its registry entry: training samples its values from
    its own range and the simulator applies it, with no other edit."""
    from pipeline.world.faults import FAULT_KINDS, FaultKind

    applied = []

    class Sticky(FaultKind):  # a motor with a fraction of its torque, from its own range
        name, value_help = "sticky", "torque fraction"

        def training_range(self, joint, level):
            return (0.6, 0.9)

        def apply(self, actuation, index, value):
            applied.append((index, value))
            actuation.torque_limit[index] *= value

    monkeypatch.setitem(FAULT_KINDS, "sticky", Sticky())
    out = _micro(tmp_path, "sticky", "--fault-kind", "sticky")
    assert json.loads((Path(out["run_dir"]) / "config.json").read_text())["fault_kind"] == "sticky"
    assert out["updates"] > 0 and applied
    assert all(0.6 <= value <= 0.9 for _, value in applied)  # training episodes, drawn from its range
    assert (Path(out["run_dir"]) / "results.json").is_file()


def test_the_hidden_experiment_trains_its_kinds_and_evaluates_at_its_own_cases(tmp_path):
    """``--experiment hidden``: the twelve front-leg tasks of three kinds train, and every split is
    evaluated at the experiment's own cases, never at Fig. 3's."""
    from pipeline.learn.tasks import split_cases, task_splits, validation_split

    out = _micro(tmp_path, "hidden", "--experiment", "hidden")
    results = json.loads((Path(out["run_dir"]) / "results.json").read_text())
    own = split_cases("hidden")
    assert results["split_cases"] == {split: list(cases) for split, cases in own.items()}
    by_split = {}
    for r in results["records"]:
        by_split.setdefault(r["split"], set()).add((r["task"], r["case"]))
    for split in ("train", "test"):
        assert by_split[split] == {(t, c) for t in task_splits("hidden")[split] for c in own[split]}
    validation = validation_split("hidden")
    assert by_split["validation"] == {(t, c) for t in validation["tasks"] for c in validation["cases"]}
    assert not set(results["cases"]) & {"one", "two"}
    assert (Path(out["run_dir"]) / "fig3_bars.png").is_file()


def test_a_fault_kind_that_cannot_train_is_one_error_line(tmp_path, monkeypatch, capsys):
    recipe = _recipe()
    code, _, err = run_cli(recipe.cli, ["--preset", "smoke", "--fault-kind", "rusty", "--runs-dir",
                                        str(tmp_path)], monkeypatch, capsys)
    assert code == 2
    assert err.strip().splitlines() == [
        "error: unknown fault_kind 'rusty'; valid choices: stuck, free, weak, offset"]
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("per_step, expected", [("0", 8), ("2", 2)])
def test_adaptation_contexts_per_step_sets_the_cross_entropys_sample(tmp_path, monkeypatch, per_step,
                                                                     expected):
    from pipeline.learn.adaptation_contexts import AdaptationContexts

    asked = []
    original = AdaptationContexts.sample

    def spy(self, per_task, generator=None):
        asked.append(per_task)
        return original(self, per_task, generator)

    monkeypatch.setattr(AdaptationContexts, "sample", spy)
    # every round's collection, due a round later from the background: the second round's steps read it
    _micro(tmp_path, f"per-step-{per_step}", "--adaptation-contexts-per-step", per_step,
           "--adaptation-contexts-per-task", "8", "--adaptation-contexts-every", "1")
    assert asked and set(asked) == {expected}  # every gradient step, the same share of the store


def test_training_with_onset_in_part_of_the_episodes_runs_and_records_it(tmp_path, monkeypatch):
    """The recipe's env gets the drawn onset (the sims see it at reset), the config records it."""
    from pipeline.world.pybullet_sim import QuadrupedSim

    onsets = []
    reset = QuadrupedSim.reset

    def spy(self, fault=None, **kwargs):
        onsets.append(kwargs.get("onset"))
        return reset(self, fault, **kwargs) if fault is not None else reset(self, **kwargs)

    monkeypatch.setattr(QuadrupedSim, "reset", spy)
    run = _run(tmp_path, "onset", "--onset-fraction", "0.5", "--onset-range", "0.2", "1.5")
    drawn = [o for o in onsets if o is not None]
    assert drawn and all(0.2 <= o < 1.5 for o in drawn) and None in onsets  # some from the start
    config = json.loads((Path(run["run_dir"]) / "config.json").read_text())
    assert config["onset_fraction"] == 0.5 and config["onset_range"] == [0.2, 1.5]


@pytest.mark.parametrize("critic", ["twin_v", "ensemble_v", "ensemble"])
def test_each_critic_form_trains_and_its_checkpoint_loads_as_a_policy(tmp_path, critic):
    """The default form (twin) is the micro run above; the others, with 4 Q nets for an ensemble."""
    from pipeline.evaluation.policies import load_policy, untrained_policy
    from pipeline.learn.checkpoint import CHECKPOINT_FORMAT

    out = _micro(tmp_path, critic, "--critic", critic, "--num-critics", "4", "--critic-subset", "2")
    results = json.loads((Path(out["run_dir"]) / "results.json").read_text())
    assert out["updates"] == 4 and "loss_qvalue" in out["first_losses"]
    assert ("loss_value" in out["first_losses"]) == critic.endswith("_v")
    assert "validation/Ref+MetaRL" in results["summary"]
    policy = load_policy(str(Path(out["run_dir"]) / "checkpoints" / "last.pt"))
    assert policy.spec.config["critic"] == critic
    fresh = untrained_policy(policy.spec.config, CHECKPOINT_FORMAT)
    trained = dict(policy.agent.actor.named_parameters())
    assert any(not torch.equal(trained[n], p) for n, p in fresh.agent.actor.named_parameters())
