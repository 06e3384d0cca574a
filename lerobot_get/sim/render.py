"""Pictures of one env of a task (env videos, eval GIFs), MuJoCo offscreen."""

from __future__ import annotations

import io
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image

from lerobot_get.hands.files import write_atomic


class TaskRenderer:
    """RGB frames (height, width, 3) of env ``env`` of a :class:`~lerobot_get.sim.task.CubeRotation`.

    It draws from that env's own model, so the cube has the size its randomisation gave it.
    """

    def __init__(self, task, env: int = 0, width: int = 320, height: int = 240):
        model = task.sim.models[env]
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self.task, self.env = task, env
        self.renderer = mujoco.Renderer(model, height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.distance, self.camera.azimuth, self.camera.elevation = 0.4, 150.0, -40.0
        self.camera.lookat[:] = task.palm_pos + np.array([0.0, 0.0, 0.06])

    def __call__(self) -> np.ndarray:
        self.renderer.update_scene(self.task.sim.forward(self.env), self.camera)
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()


def save_gif(frames: list[np.ndarray], path: str | Path, fps: int = 20) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(f) for f in frames]
    buffer = io.BytesIO()
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    write_atomic(path, buffer.getvalue())
    return path
