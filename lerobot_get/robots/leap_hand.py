"""``LeapHand``: any LEAP hand variant as a LeRobot robot; ``backend="sim"`` is its MuJoCo twin.

Angles are the simulator's joint angles in radians (``<joint>.pos``); on the motors, angle = joint
angle + pi (180 degrees = the flat open hand), 4096 ticks per turn. Every target is checked (finite,
every joint given) before a byte goes on the bus (a bad one is refused, nothing is sent), clamped to
``max_relative_target`` from the present angle, to the joint limits, and last to the motor's safe
tick range (one turn around its calibrated zero, whatever the description says). Any error on the bus, Ctrl-C
inside a bus transfer, a lost-packet streak, an over-temperature reading or a stalled motor, a
disconnect, or the process ending while connected: torque off (the hand goes limp) by a broadcast
packet no reply can block, then the port closed.
A connected hand attaches itself to GET's processors, so a checkpoint run by ``lerobot-rollout``
knows which variant it drives.
Cameras (``--robot.cameras``, LeRobot's camera configs) are read with the joints each frame into
``<name>`` (height, width, 3); on the twin a ``leap_twin`` camera renders its scene.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import math

import numpy as np
from dynamixel_sdk import BROADCAST_ID
from lerobot.cameras import make_cameras_from_configs
from lerobot.motors.dynamixel import OperatingMode
from lerobot.motors.dynamixel.tables import X_SERIES_CONTROL_TABLE
from lerobot.robots.robot import Robot
from lerobot.robots.utils import ensure_safe_goal_position

from lerobot_get.conventions import ACTION_SCALE
from lerobot_get.errors import RobotError
from lerobot_get.hands import get_hand
from lerobot_get.hands.spec import JOINT_LIMIT_RAD
from lerobot_get.robots.config_leap_hand import LeapHandConfig
from lerobot_get.robots.control_rate import ControlRateGuard
from lerobot_get.robots.motor_setup import setup_hand_motors
from lerobot_get.robots.motors import LeapMotorsBus, hand_motors
from lerobot_get.robots.twin_camera import LeapTwinCamera
from lerobot_get.session import attach_hand, detach_hand
from lerobot_get.sim.task import CubeRotation, Randomization, TaskConfig

logger = logging.getLogger(__name__)
TICKS_PER_RAD = 4096 / (2 * math.pi)
RAD_PER_S_PER_TICK = 0.229 * 2 * math.pi / 60  # X series: Present_Velocity in 0.229 rev/min
SIDE_JOINTS = ("0", "4", "8")
TORQUE_ENABLE = X_SERIES_CONTROL_TABLE["Torque_Enable"][0]
STALL_CHECKS = 3  # health checks in a row at or above over_current_ma that count as a stall
OPEN_POSE_TOLERANCE = 0.035  # rad (2 degrees): homing leaves each motor within a tick of 180 degrees


def to_ticks(q: float) -> int:
    return int(round((q + math.pi) * TICKS_PER_RAD))


# The one turn around the calibrated zero that every hand's joint limits lie in (hands.spec): a goal
# outside it would wind the motor (current-based position mode follows multi-turn goals), so every
# goal is clamped into it whatever the hand's description says.
SAFE_TICKS = (to_ticks(-JOINT_LIMIT_RAD), to_ticks(JOINT_LIMIT_RAD) - 1)  # (0, 4095)


def goal_ticks(q: float) -> int:
    """Goal_Position for a joint target ``q`` (rad), clamped into :data:`SAFE_TICKS`."""
    return min(max(to_ticks(q), SAFE_TICKS[0]), SAFE_TICKS[1])


def to_rad(ticks: int) -> float:
    return ticks / TICKS_PER_RAD - math.pi


class HandSafetyError(RuntimeError):
    """The hand was stopped (torque off) for its own safety; the message says why."""


class LeapHand(Robot):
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
        self.bus = (LeapMotorsBus(config.port, hand_motors(self.hand), calibration=self.calibration,
                                  baudrate=config.baudrate)
                    if config.backend == "real" else None)
        self.twin = None
        self.unexpected_motors: list[int] = []
        self._steps = 0
        self._high_current: dict[str, int] = {}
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
        reads = ["pos"] + ["vel"] * self.config.read_velocity + ["current"] * self.config.read_current
        joints = {f"{j}.{r}": float for r in reads for j in self.joints}  # every .pos first: GET reads them in order
        return joints | {name: (cam.height, cam.width, 3) for name, cam in self.cameras.items()}

    @property
    def action_features(self) -> dict:
        return {f"{j}.pos": float for j in self.joints}

    @property
    def is_connected(self) -> bool:
        hand = self.twin is not None if self.bus is None else self.bus.is_connected
        return hand and all(cam.is_connected for cam in self.cameras.values())

    @property
    def is_calibrated(self) -> bool:
        return True if self.bus is None else self.bus.is_calibrated

    def connect(self, calibrate: bool = True) -> None:
        if self.bus is None:
            from lerobot_get.sim.grasps import load_grasps

            config = TaskConfig(physics=self.config.physics, randomization=Randomization(enabled=False, pushes=False))
            self.twin = CubeRotation(self.hand, load_grasps(self.hand, self.config.physics, threads=1, progress=False),
                                     1, config, threads=1, auto_reset=False)
            for cam in self.cameras.values():
                if isinstance(cam, LeapTwinCamera):
                    cam.attach(self.twin)
            try:
                self._connect_cameras()
            except BaseException:
                self.twin.close()
                self.twin = None
                raise
            attach_hand(self.hand)
            return
        self._connect_cameras()  # before the bus: a camera that fails leaves the motors untouched
        try:
            self._connect_bus(calibrate)
        except BaseException:
            self._disconnect_cameras()
            raise
        attach_hand(self.hand)

    def _connect_bus(self, calibrate: bool) -> None:
        self.bus.connect()  # pings every motor the hand has, at its baud rate; a missing one is named
        self._steps, self._high_current = 0, {}
        atexit.register(self._go_limp)  # however the process ends (a caller's error, a second Ctrl-C): limp
        found = self.bus.broadcast_ping(num_retry=self.config.retries) or {}
        self.unexpected_motors = sorted(set(found) - {int(j) for j in self.joints})
        if self.unexpected_motors:  # e.g. a finger the spec says is removed still on the bus
            logger.warning(f"leap_hand {self.hand.id}: motor id(s) {self.unexpected_motors} answer but the hand has no "
                           f"such joint; they are left untouched")
        with self._limp_on_error():
            self.bus.disable_torque(num_retry=self.config.retries)  # EEPROM registers take writes only with torque off
            if self.calibration:
                self.bus.write_calibration(self.calibration)
            elif calibrate:
                self.calibrate()
            self.configure()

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
                             "run lerobot-calibrate again")

    def calibrate(self) -> None:
        """Homing: with the hand held flat and open (every joint at 0 rad), each motor reads 180 degrees.

        The check afterwards catches a motor whose homing did not take or a finger that moved; that
        the hand really was flat is up to the person holding it.
        """
        if self.bus is None:
            print("the sim twin needs no calibration")
            return
        with self.bus.torque_disabled():  # the fingers are moved by hand
            input(f"Hold hand {self.hand.id} flat and open (every joint at 0 rad), then press Enter...")
            self.bus.reset_calibration()
            self.bus.set_half_turn_homings()
            off = {j: round(q, 3) for j, q in self._present().items() if abs(q) > OPEN_POSE_TOLERANCE}
        if off:  # a motor that ignored its homing offset, or a hand that moved while being homed
            raise HandSafetyError(f"leap_hand {self.hand.id}: after homing these joints do not read the open pose "
                                  f"(0 rad): {off}; calibration not saved, hold the hand still and run it again")
        self.calibration = self.bus.read_calibration()
        self._save_calibration()
        print(f"calibration saved to {self.calibration_fpath}")

    def configure(self) -> None:
        cfg = self.config
        with self.bus.torque_disabled():
            for joint in self.joints:
                scale = cfg.side_gain_scale if joint in SIDE_JOINTS else 1.0
                self.bus.write("Operating_Mode", joint, OperatingMode.CURRENT_POSITION.value)
                self.bus.write("Current_Limit", joint, cfg.current_limit_ma)
                self.bus.write("Position_P_Gain", joint, int(cfg.p_gain * scale))
                self.bus.write("Position_I_Gain", joint, int(cfg.i_gain * scale))
                self.bus.write("Position_D_Gain", joint, int(cfg.d_gain * scale))
        self.bus.enable_torque()

    def setup_motors(self) -> None:
        """``lerobot-setup-motors``: each motor, plugged in alone, gets its joint's id and the hand's baud rate."""
        if self.bus is None:
            print("the sim twin has no motors to set up")
            return
        setup_hand_motors(self.bus, f"leap_hand {self.hand.id}")

    def get_observation(self) -> dict[str, float]:
        cfg = self.config
        self.control_rate.tick()  # the loop calls this once a frame
        if self.bus is None:
            obs = {f"{j}.pos": float(q) for j, q in zip(self.joints, self.twin.q[0], strict=True)}
            if cfg.read_velocity:
                obs |= {f"{j}.vel": float(v) for j, v in zip(self.joints, self.twin.qd[0], strict=True)}
            return obs | self._images()
        with self._limp_on_error():
            obs = {f"{j}.pos": q for j, q in self._present().items()}
            if cfg.read_velocity:
                velocity = self.bus.sync_read("Present_Velocity", normalize=False, num_retry=cfg.retries)
                obs |= {f"{j}.vel": v * RAD_PER_S_PER_TICK for j, v in velocity.items()}
            if cfg.read_current:
                current = self.bus.sync_read("Present_Current", normalize=False, num_retry=cfg.retries)
                obs |= {f"{j}.current": float(c) for j, c in current.items()}
            if self._steps % cfg.health_every == 0:
                self._check_health()
            self._steps += 1
        return obs | self._images()

    def _images(self) -> dict[str, np.ndarray]:
        """Each camera's newest frame (height, width, 3), LeRobot's ``read_latest``."""
        return {name: cam.read_latest() for name, cam in self.cameras.items()}

    def send_action(self, action: dict[str, float]) -> dict[str, float]:
        goal = self._checked(action)
        if self.bus is None:
            target = np.array([goal[j] for j in self.joints])
            self.twin.step(np.clip((target - self.twin.target[0]) / ACTION_SCALE, -1, 1)[None])
            return {f"{j}.pos": float(t) for j, t in zip(self.joints, self.twin.target[0], strict=True)}
        with self._limp_on_error():
            if self.config.max_relative_target is not None:
                present = self._present()
                goal = ensure_safe_goal_position({j: (goal[j], present[j]) for j in self.joints},
                                                 float(self.config.max_relative_target))
                # From a present angle already past a limit the step could stay outside it (and in
                # current-based position mode the motor ignores its own position limits).
                goal = {j: min(max(g, self.lower[j]), self.upper[j]) for j, g in goal.items()}
            ticks = {j: goal_ticks(goal[j]) for j in self.joints}
            self.bus.sync_write("Goal_Position", ticks, normalize=False)
        return {f"{j}.pos": float(goal[j]) if to_ticks(goal[j]) == ticks[j] else to_rad(ticks[j]) for j in self.joints}

    def disconnect(self) -> None:
        self._disconnect_cameras()
        if self.bus is None:
            detach_hand(self.hand)
            if self.twin is not None:
                self.twin.close()
                self.twin = None
            return
        self._go_limp()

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

    def _present(self) -> dict[str, float]:
        """Joint angles (rad) in one sync read."""
        ticks = self.bus.sync_read("Present_Position", normalize=False, num_retry=self.config.retries)
        return {j: to_rad(ticks[j]) for j in self.joints}

    def _check_health(self) -> None:
        temperature = self.bus.sync_read("Present_Temperature", normalize=False, num_retry=self.config.retries)
        hot = {j: t for j, t in temperature.items() if t > self.config.temperature_limit_c}
        if hot:
            raise HandSafetyError(f"leap_hand {self.hand.id}: motor(s) over {self.config.temperature_limit_c} C: "
                                  f"{hot}; torque off")
        # Current-based position mode caps the current at current_limit_ma, so an overload shows as a
        # motor held near that cap: a stall (a finger blocked, pushing), which heats the motor.
        current = self.bus.sync_read("Present_Current", normalize=False, num_retry=self.config.retries)
        for j, c in current.items():
            self._high_current[j] = self._high_current.get(j, 0) + 1 if abs(c) >= self.config.over_current_ma else 0
        stalled = {j: current[j] for j, n in self._high_current.items() if n >= STALL_CHECKS}
        if stalled:
            raise HandSafetyError(f"leap_hand {self.hand.id}: motor(s) at >= {self.config.over_current_ma} mA for "
                                  f"{STALL_CHECKS} health checks in a row (stalled): {stalled}; torque off")

    def _go_limp(self) -> None:
        """Torque off on every motor and the port closed, even when motors have stopped answering."""
        atexit.unregister(self._go_limp)
        detach_hand(self.hand)
        if self.bus is None or not self.bus.is_connected:
            return
        port, packets = self.bus.port_handler, self.bus.packet_handler
        try:
            port.is_using = False  # a transfer cut short (Ctrl-C mid-read) leaves the port marked busy
            for _ in range(2):  # one packet every motor obeys and none answers: no reply to lose
                packets.write1ByteTxOnly(port, BROADCAST_ID, TORQUE_ENABLE, 0)
            try:
                self.bus.disable_torque(num_retry=self.config.retries)  # then confirmed motor by motor
            except (ConnectionError, RuntimeError) as e:
                logger.warning(f"leap_hand {self.hand.id}: not every motor confirmed torque off ({e}); "
                               "the broadcast torque-off was sent")
        finally:
            port.closePort()

    @contextlib.contextmanager
    def _limp_on_error(self):
        """Any exception (Ctrl-C included) inside: torque off and port closed, then re-raised."""
        try:
            yield
        except BaseException:
            try:
                self._go_limp()
            except Exception:
                logger.exception(f"leap_hand {self.hand.id}: going limp failed")
            raise
