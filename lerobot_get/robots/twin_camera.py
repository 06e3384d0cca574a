"""``type: leap_twin``: a camera of the LEAP hand's MuJoCo twin, for ``--robot.backend=sim``.

A LeRobot camera (:class:`lerobot.cameras.Camera`) whose frames are offscreen renders of the twin's scene
(:class:`~lerobot_get.sim.render.TaskRenderer`: the hand, the cube, a light backdrop), so recordings of the
twin carry video like those of the real hand with an OpenCV or RealSense camera::

    --robot.backend=sim --robot.cameras='{scene: {type: leap_twin, width: 320, height: 240}}'

Each read renders the twin as it is at that moment (the twin moves only when the robot is sent an action),
so ``read``, ``async_read`` and ``read_latest`` are the same call. The robot attaches its twin before it
connects the camera; the camera renders nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from lerobot.cameras import Camera, CameraConfig

from lerobot_get.conventions import FPS
from lerobot_get.errors import RobotError

TWIN_CAMERA = "leap_twin"


@CameraConfig.register_subclass(TWIN_CAMERA)
@dataclass(kw_only=True)
class LeapTwinCameraConfig(CameraConfig):
    """``type: leap_twin`` in ``--robot.cameras`` (each field's comment says its unit; draccus shows them).

    Args:
        fps: frames per second LeRobot expects (a frame is rendered at each read whatever the rate).
        width, height: frame size, pixels.
        distance: m from the point looked at (above the palm).
        azimuth: degrees around the vertical axis.
        elevation: degrees; negative looks down on the hand.
        shadows: render shadows (~0.1 s more a frame on a CPU renderer).
    """

    fps: int | None = FPS     # a frame is rendered at each read, whatever the loop's rate; LeRobot asks for one
    # On a CPU renderer (Mesa's llvmpipe) 320x240 takes ~28 ms a frame, 640x480 ~67 ms: past a 20 Hz loop's 50 ms.
    width: int | None = 320
    height: int | None = 240
    distance: float = 0.33    # m from the point looked at (above the palm)
    azimuth: float = 150.0    # degrees around the vertical axis
    elevation: float = -40.0  # degrees; negative looks down on the hand
    # Shadows cost a 4096-px shadow map a frame: ~0.1 s more on a CPU renderer. On a GPU either is quick.
    shadows: bool = False


class LeapTwinCamera(Camera):
    """RGB frames (height, width, 3) uint8 of the twin of a connected ``LeapHand(backend="sim")``.

    Args:
        config: the camera's settings (frame size, viewpoint, shadows).
    """

    def __init__(self, config: LeapTwinCameraConfig):
        super().__init__(config)
        self.config = config
        self.task = None
        self.renderer = None

    def __str__(self) -> str:
        return f"LeapTwinCamera({self.width}x{self.height})"

    def attach(self, task) -> None:
        """Give the camera the twin to render (the robot does, before the camera connects).

        Args:
            task: the twin, a :class:`~lerobot_get.sim.task.CubeRotation`; its env 0 is drawn.
        """
        self.task = task

    @property
    def is_connected(self) -> bool:
        """Whether the renderer is open."""
        return self.renderer is not None

    @staticmethod
    def find_cameras() -> list[dict[str, Any]]:
        """LeRobot's camera discovery.

        Returns:
            Nothing (an empty list): a twin camera exists with the twin, not on a bus.
        """
        return []  # nothing to find: it exists with the twin

    def connect(self, warmup: bool = True) -> None:
        """Open the offscreen renderer on the attached twin.

        Args:
            warmup: render one frame now (the first is the slowest).

        Raises:
            RobotError: no twin attached (not a ``--robot.backend=sim`` robot's camera), or MuJoCo cannot
                render offscreen (``MUJOCO_GL``).
        """
        from lerobot_get.sim.render import TaskRenderer

        if self.task is None:
            raise RobotError(f"{self}: a {TWIN_CAMERA} camera renders the LEAP hand's twin; give it in --robot.cameras "
                             "of --robot.type=leap_hand --robot.backend=sim")
        try:
            renderer = TaskRenderer(self.task, 0, self.width, self.height)
        except Exception as e:  # no offscreen OpenGL (MUJOCO_GL), a frame larger than the driver allows
            raise RobotError(f"{self}: MuJoCo cannot render offscreen ({type(e).__name__}: "
                             f"{(str(e).splitlines() or [''])[0]}); set MUJOCO_GL=egl (or osmesa)") from None
        cfg = self.config
        renderer.camera.distance, renderer.camera.azimuth, renderer.camera.elevation = (cfg.distance, cfg.azimuth,
                                                                                       cfg.elevation)
        renderer.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = cfg.shadows
        self.renderer = renderer
        if warmup:
            self.read()

    def read(self) -> np.ndarray:
        """Render the twin as it is now.

        Returns:
            (height, width, 3) uint8 RGB.

        Raises:
            RobotError: the camera is not connected.
        """
        if self.renderer is None:
            raise RobotError(f"{self} is not connected")
        return self.renderer()

    def async_read(self, timeout_ms: float = 200) -> np.ndarray:
        """:meth:`read` (the twin renders on demand; there is no capture thread to wait for).

        Args:
            timeout_ms: unused.

        Returns:
            (height, width, 3) uint8 RGB.
        """
        return self.read()

    def read_latest(self, max_age_ms: int = 500) -> np.ndarray:
        """:meth:`read` (each frame is rendered fresh, so none is ever old).

        Args:
            max_age_ms: unused.

        Returns:
            (height, width, 3) uint8 RGB.
        """
        return self.read()

    def disconnect(self) -> None:
        """Close the renderer and forget the twin."""
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
        self.task = None
