"""Bad input: one clear error line naming the problem and the choices, exit 2, nothing written."""

import json
import subprocess
import sys

import pytest

from pipeline import rollout

CASES = [
    (["--stuck", "FL_kne=1.8"], "unknown joint 'FL_kne'", "FL_knee"),
    (["--stuck", "FL_knee=9.0"], "outside a1's limits", "[0.916, 2.697]"),
    (["--stuck", "FL_knee=abc"], "is not a number", "FL_knee"),
    (["--stuck", "FL_ab=0", "FL_hip=-0.9", "FL_knee=1.8", "FR_ab=0", "FR_hip=-0.9", "FR_knee=1.8",
      "HL_ab=0"], "7 stuck joints", "at most 6"),
    (["--robot", "lite3", "--urdf", "/nonexistent/Lite3.urdf"], "URDF not found", "--urdf"),
    (["--robot", "b2"], "invalid choice: 'b2'", "a1"),
    (["--heading", "north"], "heading 'north' is not a number", "heading"),
    (["--speed", "fast"], "speed 'fast' is not a number", "speed"),
    (["--speed", "nan"], "not a finite number", "speed"),
    (["--speed", "9"], "out of range", "1.5"),
    (["--terrain", "ice"], "invalid choice: 'ice'", "flat"),
    (["--stuck", "FL_knee=1.8", "FL_knee=2.0"], "FL_knee is named twice", "at most once"),
    (["--stuck", "FL_knee=1.8", "--fault", "FL_knee=free"], "FL_knee is named twice", "at most once"),
    (["--stuck", "FL_knee=free"], "--stuck takes JOINT=ANGLE", "--fault FL_knee=free"),
    (["--fault", "FL_knee=zap:1"], "unknown fault kind 'zap'", "stuck, free, weak"),
    (["--fault", "HR_hip=weak:2"], "out of range", "at most 1"),
    (["--stuck", "HR_knee=2.1", "--onset", "12"], "onset 12.0 s is out of range", "less than --seconds"),
    (["--onset", "3"], "--onset needs a fault", "--stuck JOINT=ANGLE"),
    (["--selection", "online"], "ref-only has no selection module", "--selection once"),
    (["--selection", "never"], "invalid choice: 'never'", "once"),
    (["--stuck", "FL_ab=0", "FL_hip=-0.9", "FL_knee=1.8", "--stuck", "FR_ab=0", "FR_hip=-0.9", "FR_knee=1.8",
      "--stuck", "HL_ab=0"], "7 stuck joints", "at most 6"),
]


@pytest.mark.parametrize("extra,problem,choices", CASES)
def test_bad_input_in_process(extra, problem, choices, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("LITE3_URDF", raising=False)
    out = tmp_path / "never"
    try:
        code = rollout.main(["--policy", "ref-only", *extra, "--out", str(out)])
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    assert problem in err and choices in err, err
    assert not out.exists()


def test_missing_lite3_urdf_names_the_flag_and_variable(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("LITE3_URDF", raising=False)
    code = rollout.main(["--policy", "ref-only", "--robot", "lite3", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and "--urdf" in err and "LITE3_URDF" in err


@pytest.mark.parametrize("extra,problem", [
    (["--policy", "magic"], "unknown policy 'magic'; valid choices: ref-only"),
])
def test_bad_input_by_subprocess_has_no_traceback(extra, problem, tmp_path):
    """The one subprocess of this entry point: the real exit code and stderr (the rest run in-process)."""
    out = tmp_path / "never"
    argv = [sys.executable, "-m", "pipeline.rollout", "--policy", "ref-only", *extra, "--out", str(out)]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and problem in lines[0], proc.stderr
    assert not out.exists()


def test_repeated_fault_flags_accumulate(tmp_path, capsys):
    out = tmp_path / "roll"
    code = rollout.main(["--policy", "ref-only", "--stuck", "FL_knee=1.8", "--stuck", "HR_hip=-1.0",
                         "--fault", "FR_knee=free", "--fault", "HL_hip=weak:0.5", "--seconds", "0.2",
                         "--out", str(out)])
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["stuck"] == {"FL_knee": 1.8, "HR_hip": -1.0}
    assert metrics["fault"] == ["FL_knee=1.8", "HR_hip=-1", "FR_knee=free", "HL_hip=weak:0.5"]
    assert "FR_knee=free" in capsys.readouterr().out
