"""``DynamixelBackend``: ``--robot.backend=real``, a LEAP hand's motors on their Dynamixel bus.

Each goal (already checked by ``LeapHand``: every joint, finite, inside the joint limits) is clamped
to ``max_relative_target`` from the present angle, to the joint limits again, and last to the motor's
safe tick range (:data:`~lerobot_get.robots.motors.SAFE_TICKS`, one turn around its calibrated zero,
whatever the description says). Any error on the bus, Ctrl-C inside a bus transfer, a lost-packet
streak, an over-temperature reading or a stalled motor, a disconnect, or the process ending while
connected: torque off (the hand goes limp) by a broadcast packet no reply can block, then the port closed.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import math
from collections.abc import Callable

from dynamixel_sdk import BROADCAST_ID
from lerobot.cameras import Camera
from lerobot.motors import MotorCalibration
from lerobot.motors.dynamixel import OperatingMode
from lerobot.motors.dynamixel.tables import X_SERIES_CONTROL_TABLE
from lerobot.robots.utils import ensure_safe_goal_position

from lerobot_get.hands.spec import Hand
from lerobot_get.robots.config_leap_hand import LeapHandConfig
from lerobot_get.robots.hand_backend import HandBackend
from lerobot_get.robots.motor_setup import setup_hand_motors
from lerobot_get.robots.motors import (
    OPEN_POSE_TOLERANCE,
    HandSafetyError,
    LeapMotorsBus,
    goal_ticks,
    hand_motors,
    to_rad,
    to_ticks,
)

logger = logging.getLogger(__name__)
RAD_PER_S_PER_TICK = 0.229 * 2 * math.pi / 60  # X series: Present_Velocity in 0.229 rev/min
SIDE_JOINTS = ("0", "4", "8")
TORQUE_ENABLE = X_SERIES_CONTROL_TABLE["Torque_Enable"][0]
STALL_CHECKS = 3  # health checks in a row at or above over_current_ma that count as a stall


class DynamixelBackend(HandBackend):
    """The motors of one LEAP hand (``bus``, a :class:`~lerobot_get.robots.motors.LeapMotorsBus`).

    Args:
        config: the robot's config (port, baud rate, gains, limits, health checks, retries).
        hand: the variant wired to the bus: which motor ids must answer, its joint limits.
        calibration: the robot's stored calibration (empty: none yet).
        save_calibration: called with the new calibration after homing, to store it.
    """

    def __init__(self, config: LeapHandConfig, hand: Hand, calibration: dict[str, MotorCalibration],
                 save_calibration: Callable[[dict[str, MotorCalibration]], None]):
        self.config = config
        self.hand = hand
        self.joints = hand.joint_names
        self.lower = dict(zip(self.joints, hand.lower, strict=True))
        self.upper = dict(zip(self.joints, hand.upper, strict=True))
        self.calibration = calibration
        self.save_calibration = save_calibration
        self.bus = LeapMotorsBus(config.port, hand_motors(hand), calibration=calibration, baudrate=config.baudrate)
        self.unexpected_motors: list[int] = []
        self._steps = 0
        self._high_current: dict[str, int] = {}

    @property
    def is_connected(self) -> bool:
        """Whether the bus's port is open."""
        return self.bus.is_connected

    @property
    def is_calibrated(self) -> bool:
        """Whether the motors hold the stored calibration."""
        return self.bus.is_calibrated

    def prepare(self, cameras: dict[str, Camera]) -> None:
        """Nothing: the motors need nothing from the cameras.

        Args:
            cameras: the robot's cameras (unused).
        """
        pass  # the motors need nothing from the cameras, which connect first: one that fails leaves them untouched

    def connect(self, calibrate: bool) -> None:
        """Open the bus, ping every motor the hand has, write the calibration (or home the hand), configure.

        Motors that answer but are not in the hand are logged and left untouched; from here on the
        process ending, or an error inside, turns the torque off.

        Args:
            calibrate: home the hand when no calibration is stored (False: the motors keep the homing they hold).

        Raises:
            ConnectionError: the port cannot be opened or a motor of the hand does not answer (LeRobot's).
        """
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

    def calibrate(self) -> None:
        """Homing: with the hand held flat and open (every joint at 0 rad), each motor reads 180 degrees.

        The check afterwards catches a motor whose homing did not take or a finger that moved; that
        the hand really was flat is up to the person holding it.

        Raises:
            HandSafetyError: a joint does not read 0 rad after homing; nothing is stored.
        """
        with self.bus.torque_disabled():  # the fingers are moved by hand
            input(f"Hold hand {self.hand.id} flat and open (every joint at 0 rad), then press Enter...")
            self.bus.reset_calibration()
            self.bus.set_half_turn_homings()
            off = {j: round(q, 3) for j, q in self._present().items() if abs(q) > OPEN_POSE_TOLERANCE}
        if off:  # a motor that ignored its homing offset, or a hand that moved while being homed
            raise HandSafetyError(f"leap_hand {self.hand.id}: after homing these joints do not read the open pose "
                                  f"(0 rad): {off}; calibration not saved, hold the hand still and run it again")
        self.calibration = self.bus.read_calibration()
        self.save_calibration(self.calibration)

    def configure(self) -> None:
        """Current-based position mode, the current limit and the PID gains (side joints scaled), torque on."""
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
        setup_hand_motors(self.bus, f"leap_hand {self.hand.id}")

    def read_joints(self) -> dict[str, float]:
        """The hand's present state: positions in one sync read (velocity, current: one more each), and
        a health check (temperature, stall) every ``health_every`` reads.

        Returns:
            ``<joint>.pos`` (rad) for every joint, then ``<joint>.vel`` (rad/s) and ``<joint>.current``
            (mA) where the config reads them.

        Raises:
            HandSafetyError: a motor over ``temperature_limit_c`` or stalled (torque off first).
        """
        cfg = self.config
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
        return obs

    def send_targets(self, goal: dict[str, float]) -> dict[str, float]:
        """One sync write of Goal_Position (with ``max_relative_target`` set, after one sync read to clamp against).

        Args:
            goal: joint -> absolute target, rad, every joint, finite and inside its limits.

        Returns:
            ``<joint>.pos`` -> the target written, rad: at most ``max_relative_target`` from the present
            angle, inside the joint limits, and as the clamped tick value where ``SAFE_TICKS`` cut it.
        """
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
        """Torque off on every motor (a broadcast first, then confirmed per motor) and the port closed."""
        self._go_limp()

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
        if not self.bus.is_connected:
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
