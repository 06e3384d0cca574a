"""``LeapHand``: any LEAP hand variant as a LeRobot robot, on its motors or as its MuJoCo twin.

``--robot.backend`` picks, once at construction, what is driven: ``real`` the Dynamixel bus
(:class:`~lerobot_get.robots.dynamixel_backend.DynamixelBackend`: clamps, health checks, torque off on
any error), ``sim`` the MuJoCo twin (:class:`~lerobot_get.robots.twin_backend.TwinBackend`). Both take
the same actions and give the same observations, the simulator's joint angles in radians
(``<joint>.pos``). Whichever it is, every target is checked here first (every joint given, finite) and
clamped to the joint limits; a bad one is refused and nothing is sent. The loop's rate is checked at
every observation (``control_rate``). Cameras (``--robot.cameras``, LeRobot's camera configs) are read
with the joints each frame into ``<name>`` (height, width, 3); on the twin a ``leap_twin`` camera
renders its scene.
A connected hand attaches itself to GET's processors (:func:`lerobot_get.session.attach_hand`), so a
checkpoint run by ``lerobot-rollout`` knows which variant it drives (docs/real_hand.md, Reference).
"""

from __future__ import annotations

import logging
import math

import numpy as np
from lerobot.cameras import make_cameras_from_configs
from lerobot.motors import MotorCalibration
from lerobot.robots.robot import Robot

from lerobot_get.errors import RobotError
from lerobot_get.hands import get_hand
from lerobot_get.robots.config_leap_hand import LeapHandConfig
from lerobot_get.robots.control_rate import ControlRateGuard
from lerobot_get.robots.dynamixel_backend import DynamixelBackend
from lerobot_get.robots.hand_backend import HandBackend
from lerobot_get.robots.motors import SAFE_TICKS
from lerobot_get.robots.twin_backend import TwinBackend
from lerobot_get.session import attach_hand, detach_hand

logger = logging.getLogger(__name__)


class LeapHand(Robot):
    """``--robot.type=leap_hand``: one LEAP hand variant (``hand``), driven through its ``backend``.

    Args:
        config: the robot's settings (``--robot.*``): the variant, the backend, bus and safety settings,
            cameras, the control rate.

    Raises:
        RobotError: a stored calibration of another variant or with a far homing offset, or a camera
            that cannot be made (one line naming it).
    """

    config_class = LeapHandConfig
    name = "leap_hand"

    def __init__(self, config: LeapHandConfig):
        super().__init__(config)
        self.config = config
        self.hand = get_hand(config.hand)
        self.joints = self.hand.joint_names
        self.lower = dict(zip(self.joints, self.hand.lower, strict=True))
        self.upper = dict(zip(self.joints, self.hand.upper, strict=True))
        if self.calibration:
            self._check_calibration()
        self.backend: HandBackend = (DynamixelBackend(config, self.hand, self.calibration, self._store_calibration)
                                     if config.backend == "real" else TwinBackend(config, self.hand))
        self.control_rate = ControlRateGuard(config.control_rate_hz, "--robot.control_rate_hz")
        self.cameras = {}
        for name, camera in config.cameras.items():  # LeRobot's factory, one at a time to name a failing one
            try:  # it opens nothing yet
                self.cameras |= make_cameras_from_configs({name: camera})
            except Exception as e:  # a camera library that is not installed (pyrealsense2), a bad setting
                raise RobotError(f"robot.cameras.{name} ({camera.type}) cannot be made: {type(e).__name__}: "
                                 f"{' '.join(str(e).split())}") from None

    # --- LeRobot's interface ----------------------------------------------------------------
    @property
    def observation_features(self) -> dict:
        """LeRobot's observation features: ``<joint>.pos`` for every joint (then ``.vel``, ``.current``
        if read) -> float, and each camera's name -> its (height, width, 3) frame shape."""
        reads = ["pos"] + ["vel"] * self.config.read_velocity + ["current"] * self.config.read_current
        joints = {f"{j}.{r}": float for r in reads for j in self.joints}  # every .pos first: GET reads them in order
        return joints | {name: (cam.height, cam.width, 3) for name, cam in self.cameras.items()}

    @property
    def action_features(self) -> dict:
        """LeRobot's action features: ``<joint>.pos`` -> float (an absolute target, rad) for every joint."""
        return {f"{j}.pos": float for j in self.joints}

    @property
    def is_connected(self) -> bool:
        """Whether the backend and every camera are connected."""
        return self.backend.is_connected and all(cam.is_connected for cam in self.cameras.values())

    @property
    def is_calibrated(self) -> bool:
        """Whether the hand's angles are the simulator's (always on the twin)."""
        return self.backend.is_calibrated

    def connect(self, calibrate: bool = True) -> None:
        """The cameras, then the hand (a camera that fails leaves the motors untouched); then the hand attached
        to GET's processors (:func:`~lerobot_get.session.attach_hand`).

        Args:
            calibrate: home the hand when no calibration is stored.

        Raises:
            RobotError: a camera cannot connect (the others are closed again); the backend's errors.
        """
        self.backend.prepare(self.cameras)
        try:
            self._connect_cameras()
        except BaseException:
            self.backend.disconnect()
            raise
        try:
            self.backend.connect(calibrate)
        except BaseException:
            self._disconnect_cameras()
            raise
        attach_hand(self.hand)

    def calibrate(self) -> None:
        """Home the hand (``lerobot-calibrate``); the twin needs none."""
        self.backend.calibrate()

    def configure(self) -> None:
        """Apply the config's control settings to the hand (modes, gains, current limit; none on the twin)."""
        self.backend.configure()

    def setup_motors(self) -> None:
        """``lerobot-setup-motors``: each motor, plugged in alone, gets its joint's id and the hand's baud rate."""
        self.backend.setup_motors()

    def get_observation(self) -> dict[str, float | np.ndarray]:
        """One frame, and one tick of the control-rate guard.

        Returns:
            ``<joint>.pos`` (rad; ``.vel`` rad/s, ``.current`` mA if read) and each camera's newest image,
            (height, width, 3) uint8.

        Raises:
            RobotError: the loop has run at another rate than ``control_rate_hz`` for a full window.
        """
        self.control_rate.tick()  # the loop calls this once a frame
        return self.backend.read_joints() | self._images()

    def send_action(self, action: dict[str, float]) -> dict[str, float]:
        """Drive the hand toward absolute targets.

        Args:
            action: ``<joint>.pos`` -> target, rad, for exactly the hand's joints; each clamped to its
                joint limits here.

        Returns:
            ``<joint>.pos`` -> the target the hand was given, rad, after every clamp (the backend's too).

        Raises:
            ValueError: a joint missing or unknown, or a target that is not finite; nothing is sent.
        """
        return self.backend.send_targets(self._checked(action))

    def disconnect(self) -> None:
        """Close the cameras, leave the hand safe (torque off; the twin closed) and detach it from GET's processors."""
        self._disconnect_cameras()
        self.backend.disconnect()
        detach_hand(self.hand)

    def _connect_cameras(self) -> None:
        """Each camera connected, or all of them closed again and a one-line error naming the one that failed."""
        for name, cam in self.cameras.items():
            try:
                cam.connect()
            except BaseException as e:
                self._disconnect_cameras()
                if not isinstance(e, Exception) or isinstance(e, RobotError):
                    raise
                raise RobotError(f"robot.cameras.{name} ({self.config.cameras[name].type}) cannot connect: "
                                 f"{type(e).__name__}: {' '.join(str(e).split())}") from None

    def _disconnect_cameras(self) -> None:
        for name, cam in self.cameras.items():
            if cam.is_connected:
                try:
                    cam.disconnect()
                except Exception as e:
                    logger.warning(f"leap_hand {self.hand.id}: camera {name} did not disconnect cleanly ({e})")

    def _load_calibration(self, fpath=None) -> None:
        """LeRobot's loader; a file it cannot parse is a one-line RobotError, not a draccus traceback."""
        fpath = self.calibration_fpath if fpath is None else fpath
        try:
            super()._load_calibration(fpath)
        except Exception as e:  # draccus's ParsingError / DecodingError, a JSON error, wrong types
            raise RobotError(f"calibration file {fpath} is unreadable ({type(e).__name__}: "
                             f"{(str(e).splitlines() or [''])[0]}); delete it and run lerobot-calibrate") from None

    def _check_calibration(self) -> None:
        """The loaded calibration names exactly this hand's motors, each homed within one turn.

        Half-turn homing (``calibrate``) stores offset = 2047 - the raw reading, so within one turn;
        another variant's file leaves motors unhomed, and a far offset moves a motor's zero turns away.
        """
        path, names = self.calibration_fpath, set(self.calibration)
        if names != set(self.joints):
            raise RobotError(f"calibration file {path} is for motors {sorted(names, key=int)}, but hand "
                             f"{self.hand.id} has {self.joints} (another variant's file?): run lerobot-calibrate "
                             "for this hand with its own --robot.id")
        wrong = {j: c.homing_offset for j, c in self.calibration.items()
                 if c.id != int(j) or c.drive_mode not in (0, 1) or not abs(c.homing_offset) <= SAFE_TICKS[1]}
        if wrong:
            raise RobotError(f"calibration file {path}: motor(s) {sorted(wrong, key=int)} have a wrong id, drive mode "
                             f"or a homing offset past one turn (|offset| > {SAFE_TICKS[1]} ticks): {wrong}; "
                             "delete it and run lerobot-calibrate")  # which reads this file first: it stays refused

    def _store_calibration(self, calibration: dict[str, MotorCalibration]) -> None:
        """The backend's new homing, kept as this robot's calibration and written to its file."""
        self.calibration = calibration
        self._save_calibration()
        print(f"calibration saved to {self.calibration_fpath}")

    def _images(self) -> dict[str, np.ndarray]:
        """Each camera's newest frame (height, width, 3), LeRobot's ``read_latest``."""
        return {name: cam.read_latest() for name, cam in self.cameras.items()}

    # --- safety -----------------------------------------------------------------------------
    def _checked(self, action: dict[str, float]) -> dict[str, float]:
        """Absolute targets (rad) per joint, finite and within the joint limits, or a ValueError."""
        want = set(self.action_features)
        if set(action) != want:
            raise ValueError(f"leap_hand {self.hand.id}: action must give exactly {sorted(want)}; "
                             f"missing {sorted(want - set(action))}, unknown {sorted(set(action) - want)}")
        goal = {}
        for joint in self.joints:
            value = float(action[f"{joint}.pos"])
            if not math.isfinite(value):
                raise ValueError(f"leap_hand {self.hand.id}: target for joint {joint} is {value}; nothing was sent")
            goal[joint] = min(max(value, self.lower[joint]), self.upper[joint])
        return goal
