"""``LeapHandLeader``: a LEAP hand with its torque off whose joint angles are the follower's targets.

It reads the same motors through the same bus as the follower's
:class:`~lerobot_get.robots.dynamixel_backend.DynamixelBackend`
(:class:`~lerobot_get.robots.motors.LeapMotorsBus`) and reports ``<motor id>.pos`` in radians, the
follower's action names, for the joints the follower has (``follower_hand``, default the leader's own
variant), matched by motor id. A leader missing a joint the follower has is refused at connect, before
a packet is sent; a leader's joint the follower lacks is read and not given.
"""

from __future__ import annotations

from lerobot.teleoperators.teleoperator import Teleoperator

from lerobot_get.errors import RobotError
from lerobot_get.hands import get_hand
from lerobot_get.robots.config_leap_hand_leader import LeapHandLeaderConfig
from lerobot_get.robots.motor_setup import setup_hand_motors
from lerobot_get.robots.motors import OPEN_POSE_TOLERANCE, HandSafetyError, LeapMotorsBus, hand_motors, to_rad


class LeapHandLeader(Teleoperator):
    """``--teleop.type=leap_hand_leader``: a LEAP hand with its torque off, read as the follower's targets.

    Args:
        config: the leader's settings (``--teleop.*``): its port and variant, the follower's variant.
    """

    config_class = LeapHandLeaderConfig
    name = "leap_hand_leader"

    def __init__(self, config: LeapHandLeaderConfig):
        super().__init__(config)
        self.config = config
        self.hand = get_hand(config.hand)
        self.joints = self.hand.joint_names
        self.follower = get_hand(config.follower_hand) if config.follower_hand else self.hand
        self.bus = LeapMotorsBus(config.port, hand_motors(self.hand), calibration=self.calibration,
                                 baudrate=config.baudrate)

    @property
    def action_features(self) -> dict:
        """``<motor id>.pos`` -> float (rad) for every joint of the follower."""
        return {f"{j}.pos": float for j in self.follower.joint_names}

    @property
    def feedback_features(self) -> dict:
        """None: the leader takes no feedback."""
        return {}

    @property
    def is_connected(self) -> bool:
        """Whether the bus's port is open."""
        return self.bus.is_connected

    @property
    def is_calibrated(self) -> bool:
        """Whether the motors hold the stored calibration."""
        return self.bus.is_calibrated

    def connect(self, calibrate: bool = True) -> None:
        """Open the bus with torque off, and write the stored calibration (or home the hand).

        Args:
            calibrate: home the leader when no calibration is stored.

        Raises:
            RobotError: the leader lacks a joint the follower has (before the port is opened).
            ConnectionError: the port cannot be opened or a motor does not answer (LeRobot's).
        """
        missing = [j for j in self.follower.joint_names if j not in self.joints]
        if missing:  # the follower would get no target for these joints: refused before the bus is opened
            raise RobotError(f"leap_hand_leader: leader hand {self.hand.id} has joints {self.joints} but follower hand "
                             f"{self.follower.id} has {self.follower.joint_names}: no leader joint for {missing}; "
                             "use a leader built with every joint of the follower (--teleop.hand)")
        self.bus.connect()  # pings every motor the leader's hand has; a missing one is named
        self.bus.disable_torque(num_retry=self.config.retries)  # moved by hand, never driven
        if self.calibration:
            self.bus.write_calibration(self.calibration)
        elif calibrate:
            self.calibrate()

    def calibrate(self) -> None:
        """Homing, as the follower's: held flat and open (every joint at 0 rad), each motor reads 180 degrees.

        Raises:
            HandSafetyError: a joint does not read 0 rad after homing; nothing is stored.
        """
        input(f"Hold leader hand {self.hand.id} flat and open (every joint at 0 rad), then press Enter...")
        self.bus.reset_calibration()
        self.bus.set_half_turn_homings()
        off = {j: round(q, 3) for j, q in self._present().items() if abs(q) > OPEN_POSE_TOLERANCE}
        if off:
            raise HandSafetyError(f"leap_hand_leader {self.hand.id}: after homing these joints do not read the open "
                                  f"pose (0 rad): {off}; calibration not saved, hold the hand still and run it again")
        self.calibration = self.bus.read_calibration()
        self._save_calibration()
        print(f"calibration saved to {self.calibration_fpath}")

    def configure(self) -> None:
        """Torque off: the leader is moved by hand, never driven."""
        self.bus.disable_torque(num_retry=self.config.retries)

    def setup_motors(self) -> None:
        """``lerobot-setup-motors``: each motor, plugged in alone, gets its joint's id and the hand's baud rate."""
        setup_hand_motors(self.bus, f"leap_hand_leader {self.hand.id}")

    def get_action(self) -> dict[str, float]:
        """The leader's pose as the follower's action, in one sync read.

        Returns:
            ``<motor id>.pos`` -> joint angle, rad, for every joint of the follower.
        """
        present = self._present()
        return {f"{j}.pos": present[j] for j in self.follower.joint_names}

    def send_feedback(self, feedback: dict) -> None:
        """Nothing: no force feedback, the leader's motors stay limp.

        Args:
            feedback: ignored.
        """
        pass  # no force feedback: the leader's motors stay limp

    def disconnect(self) -> None:
        """Close the bus, torque off."""
        self.bus.disconnect(disable_torque=True)

    def _present(self) -> dict[str, float]:
        ticks = self.bus.sync_read("Present_Position", normalize=False, num_retry=self.config.retries)
        return {j: to_rad(ticks[j]) for j in self.joints}
