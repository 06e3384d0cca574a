"""The LEAP hand's Dynamixel bus: LeRobot's ``DynamixelMotorsBus`` taught the XC330-M288-T, and its angles.

LeRobot 0.6 knows XC330-T288/T181 but not the 5 V M288 the LEAP hand is built from (model number
1240, ROBOTIS e-Manual). Its registers are the X-series table, so the subclass only extends the
class-level model tables; LeRobot itself is untouched.

Angles are the simulator's joint angles in radians; on the motors, angle = joint angle + pi (180 degrees
= the flat open hand), 4096 ticks per turn. The follower (``dynamixel_backend``) and the leader
(``leap_hand_leader``) share these conversions.
"""

from __future__ import annotations

import math
from copy import deepcopy

from lerobot.motors import Motor, MotorNormMode
from lerobot.motors.dynamixel import DynamixelMotorsBus
from lerobot.motors.dynamixel.tables import (
    X_SERIES_BAUDRATE_TABLE,
    X_SERIES_CONTROL_TABLE,
    X_SERIES_ENCODINGS_TABLE,
)

from lerobot_get.hands import Hand
from lerobot_get.hands.checks import JOINT_LIMIT_RAD

LEAP_MOTOR = "xc330-m288"
LEAP_MODEL_NUMBER = 1240
LEAP_BAUDRATE = 4_000_000  # the LEAP hand's default
TICKS_PER_RAD = 4096 / (2 * math.pi)
OPEN_POSE_TOLERANCE = 0.035  # rad (2 degrees): homing leaves each motor within a tick of 180 degrees


class HandSafetyError(RuntimeError):
    """The hand was stopped (torque off) for its own safety; the message says why (a motor too hot,
    stalled, or not at the open pose after homing)."""


def to_ticks(q: float) -> int:
    """The motor position of a joint angle.

    Args:
        q: joint angle, rad (0 = the flat open hand).

    Returns:
        Position in ticks, ``round((q + pi) · 4096 / 2pi)``, unclamped (2048 at 0 rad).
    """
    return int(round((q + math.pi) * TICKS_PER_RAD))


def to_rad(ticks: int) -> float:
    """The joint angle of a motor position (the inverse of :func:`to_ticks`).

    Args:
        ticks: motor position, ticks (4096 per turn, 2048 = 0 rad).

    Returns:
        Joint angle, rad.
    """
    return ticks / TICKS_PER_RAD - math.pi


# The one turn around the calibrated zero that every hand's joint limits lie in (hands.spec): a goal
# outside it would wind the motor (current-based position mode follows multi-turn goals), so every
# goal is clamped into it whatever the hand's description says.
SAFE_TICKS = (to_ticks(-JOINT_LIMIT_RAD), to_ticks(JOINT_LIMIT_RAD) - 1)  # (0, 4095)


def goal_ticks(q: float) -> int:
    """The Goal_Position a joint target is written as.

    Args:
        q: joint target, rad.

    Returns:
        Ticks, :func:`to_ticks` clamped into :data:`SAFE_TICKS` (0..4095: one turn around the zero).
    """
    return min(max(to_ticks(q), SAFE_TICKS[0]), SAFE_TICKS[1])


def _with(table: dict, value) -> dict:
    return {**deepcopy(table), LEAP_MOTOR: value}


class LeapMotorsBus(DynamixelMotorsBus):
    """LeRobot's ``DynamixelMotorsBus`` that knows the XC330-M288-T and opens the port at the hand's rate.

    Args:
        port: the serial port, e.g. ``/dev/ttyUSB0``.
        motors: joint name -> LeRobot ``Motor`` (:func:`hand_motors`).
        calibration: joint name -> ``MotorCalibration``, or None (uncalibrated).
        baudrate: bits per second the motors speak (the LEAP hand's 4 Mbps by default).
    """

    model_ctrl_table = _with(DynamixelMotorsBus.model_ctrl_table, X_SERIES_CONTROL_TABLE)
    model_encoding_table = _with(DynamixelMotorsBus.model_encoding_table, X_SERIES_ENCODINGS_TABLE)
    model_number_table = _with(DynamixelMotorsBus.model_number_table, LEAP_MODEL_NUMBER)
    model_resolution_table = _with(DynamixelMotorsBus.model_resolution_table, 4096)
    model_baudrate_table = _with(DynamixelMotorsBus.model_baudrate_table, X_SERIES_BAUDRATE_TABLE)
    default_baudrate = LEAP_BAUDRATE

    def __init__(self, port: str, motors: dict[str, Motor], calibration=None, baudrate: int = LEAP_BAUDRATE):
        super().__init__(port, motors, calibration)
        # The SDK opens the port at self.baudrate (1 Mbps unless told): the connect handshake must
        # already ping at the hand's rate, or every motor looks missing.
        self.port_handler.baudrate = baudrate
        self.default_baudrate = baudrate  # the rate LeRobot's setup_motor programs into each motor


def hand_motors(hand: Hand) -> dict[str, Motor]:
    """The bus's motors for a hand.

    Args:
        hand: the variant wired to the bus.

    Returns:
        joint name -> ``Motor(id = int(name), "xc330-m288", degrees)``, one per joint the hand has.
    """
    return {name: Motor(int(name), LEAP_MOTOR, MotorNormMode.DEGREES) for name in hand.joint_names}


def check_hand(port: str, hand: Hand, baudrate: int = LEAP_BAUDRATE) -> dict:
    """Broadcast-ping the bus (``hand check``): which motors the hand expects, which answer, their voltage
    and temperature. Reads only: nothing is written to a motor.

    Args:
        port: the serial port, e.g. ``/dev/ttyUSB0``.
        hand: the variant the hand is built as (which motor ids must answer).
        baudrate: bits per second.

    Returns:
        ``port``, ``hand``, ``baudrate``; ``motors``: per answering motor ``id``, ``model_number``,
        ``expected``, ``voltage_v`` (V) and ``temperature_c`` (C); ``missing`` and ``unexpected`` motor ids,
        and ``wrong_model`` (ids that are not an XC330-M288, model 1240).

    Raises:
        ConnectionError: the port cannot be opened.
    """
    bus = LeapMotorsBus(port, hand_motors(hand), baudrate=baudrate)
    try:
        opened = bus.port_handler.openPort()
    except OSError as e:  # serial.SerialException is one
        raise ConnectionError(f"cannot open serial port {port}: {e}") from None
    if not opened:
        raise ConnectionError(f"cannot open serial port {port}")
    try:
        found = bus.broadcast_ping(num_retry=1) or {}  # one packet; every motor on the bus answers
        expected = {int(j) for j in hand.joint_names}
        motors = []
        for motor_id, model in sorted(found.items()):
            voltage, _, _ = bus.packet_handler.read2ByteTxRx(
                bus.port_handler, motor_id, X_SERIES_CONTROL_TABLE["Present_Input_Voltage"][0])
            temperature, _, _ = bus.packet_handler.read1ByteTxRx(
                bus.port_handler, motor_id, X_SERIES_CONTROL_TABLE["Present_Temperature"][0])
            motors.append({"id": motor_id, "model_number": model, "expected": motor_id in expected,
                           "voltage_v": voltage / 10, "temperature_c": temperature})
    finally:
        bus.port_handler.closePort()
    return {"port": port, "hand": hand.id, "baudrate": baudrate, "motors": motors,
            "missing": sorted(expected - set(found)), "unexpected": sorted(set(found) - expected),
            "wrong_model": sorted(i for i, m in found.items() if m != LEAP_MODEL_NUMBER)}
