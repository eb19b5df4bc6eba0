"""Video of a rollout: the file, its frames and size; the red stuck link; bad paths."""

from __future__ import annotations

import json

import imageio.v2 as imageio  # the sim2sim extra: make test installs it, so a missing one fails
import pytest

from pipeline import rollout


def test_rollout_writes_a_video_of_one_frame_per_control_step(tmp_path):
    video = tmp_path / "knee.mp4"
    assert rollout.main(["--policy", "ref-only", "--stuck", "HR_knee=2.1", "--seconds", "1", "--video",
                         str(video), "--out", str(tmp_path / "roll")]) == 0
    reader = imageio.get_reader(str(video))
    frames = [frame for frame in reader]
    assert len(frames) == 50 and frames[0].shape == (360, 640, 3)  # 1 s at 50 fps, 640x360
    assert reader.get_meta_data()["fps"] == pytest.approx(50.0)
    metrics = json.loads((tmp_path / "roll" / "metrics.json").read_text())
    assert metrics["video"]["frames"] == 50 and metrics["video"]["render_s"] > 0
    # the stuck link is drawn red: strongly red pixels exist (the rest is grey, white and blue)
    frame = frames[25].astype(int)
    red = (frame[..., 0] > 150) & (frame[..., 1] < 80) & (frame[..., 2] < 80)
    assert red.sum() > 20


def test_a_healthy_video_has_no_red(tmp_path):
    video = tmp_path / "healthy.mp4"
    assert rollout.main(["--policy", "ref-only", "--seconds", "0.4", "--video", str(video),
                         "--out", str(tmp_path / "roll")]) == 0
    frame = imageio.get_reader(str(video)).get_data(10).astype(int)
    assert ((frame[..., 0] > 150) & (frame[..., 1] < 80) & (frame[..., 2] < 80)).sum() == 0


@pytest.mark.parametrize("name, problem", [("clip.avi", "is not an .mp4 file"),
                                           ("missing/clip.mp4", "does not exist")])
def test_a_bad_video_path_is_one_line_and_nothing_is_written(tmp_path, capsys, name, problem):
    code = rollout.main(["--policy", "ref-only", "--video", str(tmp_path / name),
                         "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and problem in err[0]
    assert not (tmp_path / "o").exists() and not list(tmp_path.glob("*.mp4"))


def test_the_ground_is_a_checkerboard_seen_from_the_camera():
    import pybullet

    from pipeline.evaluation.video import GROUND, SKY, Ground, _camera_rays
    view = pybullet.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=[0, 0, 0.3], distance=1.1, yaw=50,
                                                      pitch=-20, roll=0, upAxisIndex=2)
    image = Ground(_camera_rays(64, 36))(view)
    assert (image[0] == SKY).all()  # the top row looks above the horizon
    bottom = image[-1]
    assert any((px == GROUND[0]).all() for px in bottom) and any((px == GROUND[1]).all() for px in bottom)
