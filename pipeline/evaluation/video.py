"""A rollout as a video (``--video FILE.mp4`` on ``pipeline.rollout`` and ``pipeline.deploy``).

The recorded episode (``rollout.npz``'s base pose and joint angles per control step) is
replayed pose by pose in a PyBullet world of its own and rendered headless with PyBullet's
TinyRenderer, which needs no GL: one frame per 50 Hz step (50 fps), the camera following the
base, the links below each stuck joint drawn red as in the paper's Fig. 7, and a caption line
(method, fault, time, forward speed). Replaying, not rendering inside the sim, makes one
renderer serve every engine (a MuJoCo rollout is replayed the same way) and keeps the sim's
hot loop free of rendering. Torch-free, so the deploy command can write one.

Why it looks as it does: TinyRenderer is a software rasterizer whose cost is the pixels it
fills. The textured ground plane alone took 120 ms a frame and the robot's visual meshes 80 ms
(640x360), seven times real time. So the robot is drawn from its collision shapes (boxes,
cylinders, spheres: the shapes the physics uses) and the ground is a checkerboard computed in
numpy, one ray per pixel onto z = 0; the robot's pixels come from the renderer's segmentation
mask.
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np

from pipeline.world.errors import BadInput
from pipeline.world.faults import Fault
from pipeline.world.quiet import quiet_fd
from pipeline.world.robots import JOINT_NAMES, RobotSpec

FPS = 50
WIDTH, HEIGHT = 640, 360
FOV = 55.0
"""Vertical field of view (degrees)."""
BODY_RGBA = (0.55, 0.58, 0.62, 1.0)
STUCK_RGBA = (0.85, 0.1, 0.1, 1.0)
CAMERA = {"distance": 1.1, "yaw": 50.0, "pitch": -20.0}
"""Behind and beside the robot, a little above, looking at the base (degrees)."""
TILE = 0.5
"""The ground checkerboard's square (m): the robot's speed reads off it."""
GROUND = (np.array([235, 235, 240]), np.array([170, 190, 220]))
SKY = np.array([245, 248, 252])


def _imageio():
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401  (the writer's ffmpeg binary)
    except ImportError:
        raise BadInput("--video needs imageio and imageio-ffmpeg; valid: pip install -e '.[sim2sim]' "
                       "(make test installs them)") from None
    return imageio


def check_video_path(path: str | None) -> None:
    """One line for a video file that is not an .mp4 or whose folder does not exist (and for
    missing packages), before anything runs."""
    if path is None:
        return
    if not path.endswith(".mp4"):
        raise BadInput(f"--video {path} is not an .mp4 file; valid: a path ending in .mp4")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise BadInput(f"--video {path}: folder {folder} does not exist")
    _imageio()


def write_video(path: str, data: dict, robot: RobotSpec, fault: Fault, caption: str, *,
                width: int = WIDTH, height: int = HEIGHT) -> dict:
    """Render ``data`` (``rollout.npz``'s arrays) to ``path``; returns frames, size and the
    render's wall time. The file appears only when it is complete."""
    import pybullet
    from PIL import Image, ImageDraw
    from pybullet_utils import bullet_client

    imageio = _imageio()
    started = time.perf_counter()
    with quiet_fd(1):
        p = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
    shapes = tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False)
    try:
        with shapes:
            shapes.write(shapes_as_visuals(robot.urdf))
        body = p.loadURDF(shapes.name, [0, 0, robot.base_height])
        joints = _joint_indices(p, body, robot)
        for link in range(-1, p.getNumJoints(body)):
            p.changeVisualShape(body, link, rgbaColor=BODY_RGBA)
        for name in fault.joints:  # the stuck (or faulty) joint's child link and what hangs below it
            for link in _links_below(p, body, joints[JOINT_NAMES.index(name)]):
                p.changeVisualShape(body, link, rgbaColor=STUCK_RGBA)
        projection = p.computeProjectionMatrixFOV(fov=FOV, aspect=width / height, nearVal=0.05, farVal=20.0)
        ground = Ground(_camera_rays(width, height))
        folder = os.path.dirname(os.path.abspath(path))
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".video.", suffix=".mp4")
        os.close(fd)
        steps = len(data["t"])
        heading = np.asarray(data["target_vel"][0], dtype=np.float64)
        heading = heading / max(np.linalg.norm(heading), 1e-9)
        try:
            with imageio.get_writer(tmp, fps=FPS, codec="libx264", quality=6, macro_block_size=2,
                                    ffmpeg_log_level="error") as writer:
                for k in range(steps):
                    base = np.asarray(data["base_pos"][k], dtype=np.float64)
                    quat = p.getQuaternionFromEuler(data["base_rpy"][k])
                    p.resetBasePositionAndOrientation(body, base, quat)
                    for j, qj in zip(joints, robot.to_urdf(np.asarray(data["q"][k], dtype=np.float64))):
                        p.resetJointState(body, j, qj)
                    view = p.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=base, upAxisIndex=2,
                                                               roll=0.0, **CAMERA)
                    _, _, rgba, _, seg = p.getCameraImage(width, height, view, projection, shadow=0,
                                                          renderer=pybullet.ER_TINY_RENDERER)
                    image = ground(view)
                    robot_px = np.reshape(seg, (height, width)) >= 0
                    image[robot_px] = np.reshape(rgba, (height, width, 4))[..., :3][robot_px]
                    frame = Image.fromarray(image)
                    speed = float(np.asarray(data["base_lin_vel"][k])[:2] @ heading)
                    ImageDraw.Draw(frame).text((8, 6), f"{caption}   t = {data['t'][k]:5.2f} s   "
                                                       f"v = {speed:+.2f} m/s", fill=(0, 0, 0))
                    writer.append_data(np.asarray(frame))
            os.chmod(tmp, 0o644)  # mkstemp's 0600 is for the half-written file only
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
    finally:
        p.disconnect()
        os.remove(shapes.name)
    return {"file": path, "frames": steps, "fps": FPS, "width": width, "height": height,
            "render_s": round(time.perf_counter() - started, 2), "episode_s": round(steps / FPS, 2)}


def _joint_indices(p, body, robot: RobotSpec) -> list[int]:
    by_name = {p.getJointInfo(body, j)[1].decode(): j for j in range(p.getNumJoints(body))}
    return [by_name[n] for n in robot.urdf_joint_names]


def _links_below(p, body, link: int) -> list[int]:
    """``link`` and every link whose chain of parents reaches it."""
    parents = {j: p.getJointInfo(body, j)[16] for j in range(p.getNumJoints(body))}
    out = [link]
    for j in parents:
        k = j
        while k >= 0 and k != link:
            k = parents[k]
        if k == link and j != link:
            out.append(j)
    return out


def shapes_as_visuals(urdf: str) -> str:
    """The URDF's text with each link's visual replaced by its collision geometry (no meshes
    to load or fill)."""
    import re

    with open(urdf) as f:
        text = f.read()

    def link(match):
        block = re.sub(r"<visual>.*?</visual>", "", match.group(0), flags=re.S)
        collision = re.search(r"<collision>(.*?)</collision>", block, re.S)
        if collision is None:
            return block
        return block.replace("<collision>", f"<visual>{collision.group(1)}</visual><collision>", 1)

    return re.sub(r"<link\b.*?</link>", link, text, flags=re.S)


def _camera_rays(width: int, height: int) -> np.ndarray:
    """(height, width, 3) each pixel's ray in camera coordinates (x right, y up, looking at -z)."""
    half = np.tan(np.radians(FOV) / 2)
    x = (2 * (np.arange(width) + 0.5) / width - 1) * half * width / height
    y = (1 - 2 * (np.arange(height) + 0.5) / height) * half
    return np.stack(np.broadcast_arrays(x[None, :], y[:, None], -np.ones((height, 1))), -1)


class Ground:
    """The checkerboard ground (and sky) seen through a view matrix, one ray per pixel onto z = 0.

    The camera follows the base at a fixed yaw and pitch, so the rays' world directions change
    only when the view's rotation does: they and each ray's ground offset per metre of camera
    height are kept per rotation, and a frame costs two multiply-adds per pixel and a palette
    lookup (9 ms at 640x360 against 26 ms recomputing everything in float64, both measured
    beside another job)."""

    def __init__(self, rays: np.ndarray):
        self.rays = rays
        self.palette = np.stack([*GROUND, SKY]).astype(np.uint8)
        self._rotation = None

    def _prepare(self, rot: np.ndarray) -> None:
        dirs = self.rays @ rot  # each ray in world coordinates (rot.T @ d, row-wise)
        down = dirs[..., 2] < -1e-6
        per_height = np.where(down, -1.0 / np.where(down, dirs[..., 2], -1.0), 0.0)  # s = eye_z * this
        self._step = (per_height[..., None] * dirs[..., :2] / TILE).astype(np.float32)
        self._per_height, self._down, self._rotation = per_height, down, rot

    def __call__(self, view) -> np.ndarray:
        """(height, width, 3) uint8 for ``view`` (PyBullet's column-major 4x4)."""
        world_to_cam = np.asarray(view, dtype=np.float64).reshape(4, 4).T
        rot, shift = world_to_cam[:3, :3], world_to_cam[:3, 3]
        if self._rotation is None or np.abs(rot - self._rotation).max() > 1e-6:  # PyBullet's float32 noise
            self._prepare(rot)
        eye = -rot.T @ shift
        hit = (eye[:2] / TILE).astype(np.float32) + np.float32(eye[2]) * self._step  # in tiles
        cell = (np.floor(hit[..., 0]) + np.floor(hit[..., 1])).astype(np.int64) & 1
        cell[~self._down | (eye[2] * self._per_height > 30.0)] = 2
        return self.palette[cell]
