"""The onset study: detection from an episode's decisions, the summary against the targets, the
command's bad input (fast tier) and one tiny study end to end (slow tier)."""

from __future__ import annotations

import json

import pytest

from pipeline import onset as onset_cli
from pipeline.evaluation.onset import detection, summarize

DT = 0.02


def _episode(decisions, onset_step=100):
    return {"onset_step": onset_step, "adaptation": {"decisions": decisions}}


def test_detection_is_the_first_right_decision_after_onset():
    decisions = [{"step": 60, "leg": "HR"}, {"step": 130, "leg": "FR"}, {"step": 160, "leg": "FL"}]
    found = detection(_episode(decisions), "FL", DT)
    assert found["delay_s"] == pytest.approx(60 * DT) and found["false_before"] is True
    later = detection(_episode(decisions[2:]), "FL", DT)
    assert later == {"delay_s": pytest.approx(1.2), "false_before": False}
    # right before onset (a healthy robot read as injured) is not a detection of the fault
    assert detection(_episode([{"step": 90, "leg": "FL"}]), "FL", DT)["delay_s"] is None
    assert detection(_episode([]), "FL", DT) == {"delay_s": None, "false_before": False}


def _record(method, setting="onset", **kw):
    base = {"task": "FL_knee", "case": "two", "leg": "FL", "seed": 0, "method": method, "setting": setting,
            "MELV": 0.5, "MERP": 0.9, "fell": False, "onset_step": 150, "struck": [],
            "MELV_window": 0.5, "MERP_window": 0.9, "MELV_rest": 0.5, "MERP_rest": 0.9, "MELV_after": 0.5,
            "MERP_after": 0.9, "fell_in_window": False}
    return {**base, **kw}


def test_the_summary_scores_survival_delay_recovery_and_false_switches():
    episodes = [_record("Ref-Only", fell_in_window=True), _record("Ref-Only"),
                _record("online", delay_s=0.8), _record("online", delay_s=None, MELV_after=0.3),
                _record("online", delay_s=0.6), _record("online", setting="from_start", MELV=0.5)]
    healthy = [{"seed": 0, "fell": False, "MELV": 0.7, "decisions": 1, "switches": 0},
               {"seed": 0, "fell": False, "MELV": 0.7, "decisions": 0, "switches": 0}]
    summary = summarize({"episodes": episodes, "healthy": healthy})
    assert summary["methods"]["Ref-Only"]["survival"] == 0.5
    online = summary["methods"]["online"]
    assert online["survival"] == 1.0 and online["recovery_ratio"] == pytest.approx((1.3 / 3) / 0.5)
    assert summary["detection"]["FL"] == {"episodes": 3, "detected": 2, "median_delay_s": pytest.approx(0.8)}
    assert summary["healthy"]["false_switches"] == 0 and summary["healthy"]["false_decisions"] == 1
    assert summary["targets"] == {"survival_at_least_0.98": True, "median_delay_at_most_1s": True,
                                  "no_false_switch": True, "recovery_at_least_0.9": False}


def test_mostly_missed_detections_have_no_median():
    episodes = [_record("online", delay_s=d) for d in (None, None, 0.4)]
    summary = summarize({"episodes": episodes, "healthy": []})
    assert summary["detection"]["all"]["median_delay_s"] is None
    assert summary["targets"]["median_delay_at_most_1s"] is False


@pytest.mark.parametrize("args, expected", [
    (["--onset-range", "2", "12"], "onset-range ends at 12.0 s but episodes last 15.0 s"),
    (["--onset-range", "5", "2"], "valid: 0 <= LOW < HIGH"),
    (["--hold", "0"], "online selection hold 0 is out of range"),
])
def test_bad_onset_settings_are_one_line_and_exit_2(tmp_path, args, expected, capsys):
    code = onset_cli.main(["--checkpoint", str(tmp_path / "missing.pt"), "--out", str(tmp_path / "out"),
                           *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and expected in err[0], err
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def smoke_checkpoint(tmp_path_factory):
    from recipes import meta_sac

    out = tmp_path_factory.mktemp("runs")
    run = meta_sac.main(meta_sac.parse(["--preset", "smoke", "--runs-dir", str(out), "--run-name", "s"]))
    return f"{run['run_dir']}/checkpoints/last.pt"


def test_a_checkpoint_without_a_context_is_refused(tmp_path, capsys):
    from pipeline.learn.agent import Agent, AgentConfig
    from pipeline.learn.checkpoint import save_checkpoint

    small = dict(encoder_hidden=(8,), recognizer_hidden=(8,), actor_hidden=(8,), critic_hidden=(8,))
    config = {"robot": "a1", "experiment": "forward", "adapt_steps": 10, "speed": 0.5, "eval_seconds": 1.0,
              "use_context": False, "method": "Ref+PartSAC", **small}
    weights = Agent(AgentConfig(**small)).state_dict()
    save_checkpoint(str(tmp_path / "last.pt"), {"config": config, "agent": weights})
    code = onset_cli.main(["--checkpoint", str(tmp_path / "last.pt"), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "has no selection module to run online" in err[0]


@pytest.mark.slow
def test_a_tiny_onset_study_writes_its_record_and_figure(smoke_checkpoint, tmp_path):
    out = tmp_path / "onset"
    assert onset_cli.main(["--checkpoint", smoke_checkpoint, "--out", str(out), "--tasks", "FL_knee",
                           "FL_hip",
                           "--seeds", "0", "--seconds", "6", "--onset-range", "0.5", "1.0",
                           "--healthy-seconds", "2", "--healthy-per-seed", "2", "--window", "10",
                           "--every", "5"]) == 0
    record = json.loads((out / "onset.json").read_text())
    onsets = [e for e in record["episodes"] if e["setting"] == "onset"]
    assert len(onsets) == 3 * 4 and all(25 <= e["onset_step"] < 50 for e in onsets)  # 0.5-1.0 s
    by_cell = {}
    for e in onsets:  # every method meets the same onset in a cell at one seed
        by_cell.setdefault((e["task"], e["case"]), set()).add(e["onset_step"])
    assert all(len(steps) == 1 for steps in by_cell.values())
    assert len([e for e in record["episodes"] if e["setting"] == "from_start"]) == 2 * 4
    assert len(record["healthy"]) == 2 and set(record["summary"]["targets"]) >= {"no_false_switch"}
    assert (out / "onset_timeline.png").stat().st_size > 10_000
