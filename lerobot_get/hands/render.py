"""Offscreen pictures of a hand with MuJoCo (``MUJOCO_GL=egl`` works on CPU machines with Mesa)."""

from __future__ import annotations

import io
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image

from lerobot_get.files import write_atomic
from lerobot_get.hands.mjcf import build_spec
from lerobot_get.hands.spec import Hand


def render_hand(hand: Hand, q: np.ndarray | None = None, width: int = 640, height: int = 480) -> np.ndarray:
    """An offscreen MuJoCo picture of the hand, seen from above (``MUJOCO_GL=egl`` on a CPU machine).

    Args:
        hand: the hand.
        q: (n,) joint angles in rad in the order of ``hand.joints``; default the zero, open pose.
        width, height: image size in pixels.

    Returns:
        (height, width, 3) uint8 RGB image.
    """
    spec = build_spec(hand)
    spec.worldbody.add_light(pos=[0.0, -0.3, 1.2], dir=[0.0, 0.25, -1.0], diffuse=[0.8, 0.8, 0.8])
    spec.worldbody.add_light(pos=[0.3, 0.3, 1.0], dir=[-0.3, -0.3, -1.0], diffuse=[0.4, 0.4, 0.4])
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1.0, 1.0, 0.01], pos=[0.0, 0.0, 0.3],
                            rgba=[0.82, 0.84, 0.88, 1.0], contype=0, conaffinity=0)
    spec.visual.global_.offwidth, spec.visual.global_.offheight = max(width, 640), max(height, 480)
    model = spec.compile()
    data = mujoco.MjData(model)
    if q is not None:
        for name, angle in zip(hand.joint_names, q):
            data.qpos[model.joint(name).qposadr[0]] = angle
    mujoco.mj_forward(model, data)

    camera = mujoco.MjvCamera()
    hand_geoms = model.geom_bodyid > 0
    camera.lookat[:] = (data.geom_xpos[hand_geoms].min(0) + data.geom_xpos[hand_geoms].max(0)) / 2
    camera.distance, camera.azimuth, camera.elevation = 0.36, 180.0, -65.0
    with mujoco.Renderer(model, height, width) as renderer:
        renderer.update_scene(data, camera)
        return renderer.render().copy()


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an image as a PNG file, atomically, creating its folder.

    Args:
        image: (height, width, 3) uint8 RGB (:func:`render_hand`'s).
        path: the file to write.

    Returns:
        ``path``, as a Path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    Image.fromarray(image).save(buffer, format="PNG")
    write_atomic(path, buffer.getvalue())
    return path
