"""``--robot.type=leap_hand``: a LEAP hand variant on a Dynamixel bus, or its MuJoCo twin."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from lerobot.cameras import CameraConfig
from lerobot.motors.dynamixel.tables import X_SERIES_BAUDRATE_TABLE
from lerobot.robots.config import RobotConfig

from lerobot_get.conventions import FPS
from lerobot_get.errors import RobotError
from lerobot_get.robots.motors import LEAP_BAUDRATE
from lerobot_get.robots.twin_camera import TWIN_CAMERA


@RobotConfig.register_subclass("leap_hand")
@dataclass(kw_only=True)
class LeapHandConfig(RobotConfig):
    """``--robot.*`` of ``--robot.type=leap_hand``; each field's comment gives its unit (draccus shows them
    in ``--help``). Every motor setting is checked against the XC330-M288-T's datasheet ranges here,
    before any packet is sent.

    Raises:
        ValueError: an unknown backend, no port for the real hand, a motor setting out of range,
            ``over_current_ma`` above ``current_limit_ma``, ``read_current`` on the twin, a
            ``max_relative_target`` outside (0, pi] rad or a ``control_rate_hz`` <= 0.
        RobotError: a camera without a type, frame size or rate, or a ``leap_twin`` camera on the real hand.
    """

    hand: str = "001"                        # a GET-Zero id or a user hand: decides which motors must exist
    backend: str = "real"                    # "real" (Dynamixel bus) or "sim" (the MuJoCo twin, no hardware)
    port: str = ""                           # serial port of the real hand, e.g. /dev/ttyUSB0
    baudrate: int = LEAP_BAUDRATE
    p_gain: int = 600                        # LEAP API: current-based position mode, P 600, I 0, D 200
    i_gain: int = 0
    d_gain: int = 200
    side_gain_scale: float = 0.75            # side (abduction) joints 0, 4, 8 get 0.75x the gains
    current_limit_ma: int = 350
    max_relative_target: float | None = 0.25  # rad a target may move from the present angle per step
    temperature_limit_c: int = 65            # a reading above stops the run
    over_current_ma: int = 330               # at or above for 3 health checks in a row (a stall) stops the run
    retries: int = 2                         # a read fails after 1 + retries lost / corrupt replies in a row
    health_every: int = 20                   # steps between temperature / current checks (1 s at 20 Hz)
    read_velocity: bool = False              # also observe <joint>.vel (rad/s): one more sync read per step
    read_current: bool = False               # also observe <joint>.current (mA, real hand only): one more sync read
    physics: str = "fast"                    # sim backend
    # The loop's rate (--fps / --dataset.fps) must be this; GET and its demos assume 20 Hz. Set it to run at
    # another rate on purpose (lerobot_get.robots.control_rate measures the loop).
    control_rate_hz: float = FPS
    # name -> LeRobot camera config, read each frame into observation <name> (height, width, 3), which
    # lerobot-record stores as observation.images.<name> (video). The real hand: opencv / intelrealsense; the
    # twin: leap_twin (a render of the MuJoCo scene), e.g. '{scene: {type: leap_twin, width: 320, height: 240}}'.
    cameras: dict[str, CameraConfig] = field(default_factory=dict)

    def __post_init__(self):
        self._check_cameras()  # before LeRobot's own check, which names no camera
        super().__post_init__()
        if self.backend not in ("real", "sim"):
            raise ValueError(f"robot.backend must be 'real' or 'sim', got {self.backend!r}")
        if self.backend == "real" and not self.port:
            raise ValueError("robot.port is required for the real hand (e.g. --robot.port=/dev/ttyUSB0)")
        self._check_motor_ranges()
        if self.health_every < 1:
            raise ValueError(f"robot.health_every must be >= 1 step, got {self.health_every}")
        if self.over_current_ma > self.current_limit_ma:
            raise ValueError(f"robot.over_current_ma {self.over_current_ma} is above robot.current_limit_ma "
                             f"{self.current_limit_ma}: the motors never draw that much, the check could never fire")
        if self.read_current and self.backend == "sim":
            raise ValueError("robot.read_current needs the real hand: the twin has no motor currents")
        if self.max_relative_target is not None and not 0 < self.max_relative_target <= math.pi:
            raise ValueError(f"robot.max_relative_target must be in (0, pi] rad, got {self.max_relative_target}")
        if self.control_rate_hz <= 0:
            raise ValueError(f"robot.control_rate_hz must be > 0 Hz, got {self.control_rate_hz}")

    def _check_cameras(self) -> None:
        """Each camera has its frame size (the dataset's image shape) and rate, and fits the backend."""
        for name, camera in self.cameras.items():
            if not isinstance(camera, CameraConfig):
                raise RobotError(f"robot.cameras.{name} must be a camera config with a type (opencv, intelrealsense, "
                                 f"{TWIN_CAMERA}, ...), got {camera!r}")
            settings = (camera.width, camera.height, camera.fps)
            if not all(isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in settings):
                raise RobotError(f"robot.cameras.{name} ({camera.type}) needs width and height in pixels (the "
                                 f"recorded frame size) and fps, got width={camera.width} height={camera.height} "
                                 f"fps={camera.fps}")
            if camera.type == TWIN_CAMERA and self.backend != "sim":
                raise RobotError(f"robot.cameras.{name} is a {TWIN_CAMERA} camera, a render of the MuJoCo twin: it "
                                 "needs --robot.backend=sim (on the real hand use opencv or intelrealsense)")

    def _check_motor_ranges(self) -> None:
        """Every motor setting inside the XC330-M288-T's datasheet range, refused before any packet is sent."""
        problems = [f"robot.{name} must be a whole number in [{low}, {high}]{unit}, got {getattr(self, name)!r}"
                    for name, (low, high, unit) in MOTOR_RANGES.items()
                    if isinstance(getattr(self, name), bool) or not isinstance(getattr(self, name), int)
                    or not low <= getattr(self, name) <= high]
        if not 0 < self.side_gain_scale <= 1:  # a scale above 1 would drive the side joints harder than the rest
            problems.append(f"robot.side_gain_scale must be in (0, 1], got {self.side_gain_scale}")
        if self.baudrate not in X_SERIES_BAUDRATE_TABLE:
            problems.append(f"robot.baudrate must be one the X series speaks ({sorted(X_SERIES_BAUDRATE_TABLE)}), "
                            f"got {self.baudrate}")
        if problems:
            raise ValueError("; ".join(problems))


# XC330-M288-T (ROBOTIS e-Manual): Current_Limit 0-1750 mA (0 = limp with torque on), gains 0-16383, the
# motor's own overheating shutdown at 80 C (a limit above it would never fire first). P >= 1: no P gain is
# no position control. retries >= 0: a read is tried 1 + retries times.
MOTOR_RANGES = {
    "p_gain": (1, 16383, ""), "i_gain": (0, 16383, ""), "d_gain": (0, 16383, ""),
    "current_limit_ma": (1, 1750, " mA"), "over_current_ma": (1, 1750, " mA"),
    "temperature_limit_c": (1, 80, " C"), "retries": (0, 10, ""),
}
