"""Pictures of one env of a task (env videos, eval GIFs), MuJoCo offscreen."""

from __future__ import annotations

import io
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image

from lerobot_get.files import write_atomic


class TaskRenderer:
    """RGB frames (height, width, 3) of env ``env`` of a :class:`~lerobot_get.sim.task.CubeRotation`.

    It draws from that env's own model, so the cube has the size its randomisation gave it, in front of
    a light backdrop (the scene itself has none: a texture would change its XML, which keys the grasp caches).
    """

    def __init__(self, task, env: int = 0, width: int = 640, height: int = 480):
        model = task.sim.models[env]
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self.task, self.env = task, env
        self.renderer = mujoco.Renderer(model, height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.distance, self.camera.azimuth, self.camera.elevation = 0.33, 150.0, -40.0
        self.camera.lookat[:] = task.palm_pos + np.array([0.0, 0.0, 0.035])
        shade = np.linspace(1.0, 0.0, height)[:, None, None]  # top to bottom: pale grey-blue to grey
        self.backdrop = (shade * np.array([225, 230, 238]) + (1 - shade) * np.array([165, 172, 182])).astype(np.uint8)

    def __call__(self) -> np.ndarray:
        self.renderer.update_scene(self.task.sim.forward(self.env), self.camera)
        rgb = self.renderer.render().copy()
        self.renderer.enable_segmentation_rendering()
        try:
            empty = self.renderer.render()[..., 0] < 0  # no geom at this pixel
        finally:
            self.renderer.disable_segmentation_rendering()
        rgb[empty] = np.broadcast_to(self.backdrop, rgb.shape)[empty]
        return rgb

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
