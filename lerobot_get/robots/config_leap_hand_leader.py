"""``--teleop.type=leap_hand_leader``: a second LEAP hand, torque off, moved by a person's hand."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.teleoperators.config import TeleoperatorConfig

from lerobot_get.robots.motors import LEAP_BAUDRATE


@TeleoperatorConfig.register_subclass("leap_hand_leader")
@dataclass(kw_only=True)
class LeapHandLeaderConfig(TeleoperatorConfig):
    """``--teleop.*`` of ``--teleop.type=leap_hand_leader``; each field's comment says what it is.

    Raises:
        ValueError: no ``port``.
    """

    port: str                      # serial port of the leader hand, e.g. /dev/ttyUSB1
    hand: str = "001"              # the variant the leader is built as: which motor ids must answer
    follower_hand: str = ""        # the follower's variant (--robot.hand): which joints to give; "" = the leader's
    baudrate: int = LEAP_BAUDRATE
    retries: int = 2               # a read fails after 1 + retries lost / corrupt replies in a row

    def __post_init__(self):
        if not self.port:
            raise ValueError("teleop.port is required for the leader hand (e.g. --teleop.port=/dev/ttyUSB1)")
