"""``lerobot-setup-motors`` for a LEAP hand (follower or leader): each motor gets its joint id and the baud rate.

A LEAP hand's motor ids are its joint numbers (0-15, ``hands``: the joint name is the Dynamixel id) and
the bus runs at the hand's baud rate (4 Mbps by default). Motors come from the factory as id 1 at
57600 bps, so they are set up one at a time, each alone on the bus: the person plugs one motor in,
LeRobot's ``setup_motor`` writes its id and baud rate, and the motor is pinged back at both.
"""

from __future__ import annotations

from lerobot.motors.dynamixel.tables import X_SERIES_BAUDRATE_TABLE

from lerobot_get.errors import RobotError
from lerobot_get.robots.motors import LEAP_MODEL_NUMBER, LeapMotorsBus

FACTORY_BAUDRATE = 57_600  # a new X-series motor's


def find_lone_motor(bus: LeapMotorsBus, label: str, likeliest: int | None = None) -> tuple[int, int]:
    """The one motor on the bus: ``(baud rate in bps, id)``, refused unless exactly one LEAP motor answers.

    Baud rates are tried from the likeliest (``likeliest``, the factory's, the hand's) to the rest; the
    first at which motors answer decides. A broadcast ping waits for every id, ~1 s a rate (4.5 s at 9600).

    Args:
        bus: the hand's bus, its port open.
        label: what the errors call the motor being set up (e.g. ``leap_hand 001 motor 3``).
        likeliest: a baud rate (bps) to try first, e.g. the one the previous motor was found at.

    Returns:
        (baud rate in bps, motor id) of the one motor found.

    Raises:
        RobotError: several motors answer, the one that answers is not an XC330-M288-T, or none answers
            at any rate.
    """
    rates = [r for r in (likeliest, FACTORY_BAUDRATE, bus.default_baudrate) if r is not None]
    rates = list(dict.fromkeys(rates + list(X_SERIES_BAUDRATE_TABLE)))
    for rate in rates:
        bus.set_baudrate(rate)
        found = bus.broadcast_ping() or {}
        if not found:
            continue
        if len(found) > 1:  # renaming one of several would leave two motors sharing an id
            raise RobotError(f"{label}: {len(found)} motors answer at {rate} bps (ids {sorted(found)}); "
                             "plug in only the motor being set up and run lerobot-setup-motors again")
        (motor_id, model), = found.items()
        if model != LEAP_MODEL_NUMBER:
            raise RobotError(f"{label}: the motor on the bus (id {motor_id} at {rate} bps) is model {model}, not the "
                             f"LEAP hand's XC330-M288-T ({LEAP_MODEL_NUMBER}); nothing was written")
        return rate, motor_id
    raise RobotError(f"{label}: no motor answers at any baud rate ({sorted(X_SERIES_BAUDRATE_TABLE)} bps); check "
                     "its cable and power, then run lerobot-setup-motors again")


def setup_hand_motors(bus: LeapMotorsBus, label: str) -> None:
    """Sets every motor of the bus's hand, highest id first, to its id and ``bus.default_baudrate``.

    Prompts before each motor (the person plugs in that motor alone) and pings it back at the new id and
    baud rate; the port is closed afterwards, whatever happens.

    Args:
        bus: the hand's bus (not connected: a hand being set up fails the connect handshake).
        label: the hand as the prompts and errors name it (e.g. ``leap_hand 001``).
    """
    bus._connect(handshake=False)  # LeRobot's own setup_motor opens the port this way
    rate = None  # motors of one batch come at one rate: the previous motor's is tried first
    try:
        for name in reversed(list(bus.motors)):
            motor = f"{label} motor {name}"
            input(f"Connect the controller board to motor {name} of {label} only (it alone on the bus), "
                  "then press Enter...")
            rate, motor_id = find_lone_motor(bus, motor, likeliest=rate)
            bus.setup_motor(name, initial_baudrate=rate, initial_id=motor_id)
            if bus.ping(name, num_retry=2) != LEAP_MODEL_NUMBER:
                raise RobotError(f"{motor}: does not answer as id {bus.motors[name].id} at {bus.default_baudrate} bps "
                                 "after its setup; run lerobot-setup-motors again")
            print(f"{motor}: id {bus.motors[name].id} at {bus.default_baudrate} bps (was id {motor_id} at {rate} bps)")
    finally:
        bus.port_handler.closePort()
