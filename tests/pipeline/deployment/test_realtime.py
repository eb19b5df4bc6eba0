"""The deploy loop on the wall clock: steps released at their period, overruns counted, the record."""

import json
import subprocess
import sys
import time

from pipeline.deployment.realtime import RealtimeClock
from tests.pipeline.deployment.test_export_deploy import ROOT, _checkpoint


def test_steps_are_released_a_period_apart_and_an_overrun_is_a_missed_deadline():
    clock = RealtimeClock(200.0)  # 5 ms
    start = time.perf_counter()
    for step in range(10):
        clock.wait(step)
        if step == 4:
            time.sleep(0.012)  # past its own deadline, whatever the machine's load
        clock.done(step)
    elapsed = time.perf_counter() - start
    summary = clock.summary()
    assert elapsed >= 9 * 0.005  # released on the clock, not as fast as the loop runs
    assert summary["steps"] == 10 and summary["missed_deadlines"] >= 1
    assert summary["step_ms"]["max"] >= 12.0 and summary["period_ms"] == 5.0
    assert summary["control_ms"]["max"] <= summary["step_ms"]["max"]


def test_physics_time_is_left_out_of_the_controllers_compute():
    clock = RealtimeClock(50.0)
    clock.wait(0)
    clock.physics(0.004)
    time.sleep(0.005)
    clock.done(0)
    summary = clock.summary()
    assert summary["control_ms"]["max"] < summary["step_ms"]["max"] - 3.9


def test_deploy_realtime_runs_on_the_wall_clock_and_reports_its_deadlines(tmp_path):
    """By subprocess: ``--realtime`` asks for a real-time scheduling class, not for pytest's process."""
    from pipeline.deployment.export import export

    _checkpoint(tmp_path / "last.pt")
    export(str(tmp_path / "last.pt"), str(tmp_path / "onnx"))
    argv = [sys.executable, "-m", "pipeline.deploy", "--onnx", str(tmp_path / "onnx"), "--seconds", "1",
            "--sim-hz", "500", "--realtime", "--out", str(tmp_path / "out")]
    proc = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    realtime = json.loads((tmp_path / "out" / "metrics.json").read_text())["realtime"]
    assert realtime["steps"] == 50 and realtime["period_ms"] == 20.0
    assert realtime["wall_s"] >= 49 * 0.02  # released on the clock, not as fast as the loop runs
    assert {"p50", "p99", "max"} <= realtime["control_ms"].keys() and realtime["scheduling"]
    assert 0 <= realtime["missed_deadlines"] <= 50
    assert "deadlines missed" in proc.stdout


def test_no_priority_without_realtime_is_one_line(tmp_path, capsys):
    from pipeline.deploy import main

    assert main(["--onnx", str(tmp_path), "--no-priority", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--no-priority sets the scheduling of --realtime" in err
    assert not (tmp_path / "out").exists()
