"""The real LEAP hand (Dynamixel bus, any variant) for LeRobot (``--robot.type=leap_hand``), and its
simulated twin (``--robot.backend=sim``) with its camera (``type: leap_twin`` in ``--robot.cameras``)."""

from lerobot_get.robots.config_leap_hand import LeapHandConfig
from lerobot_get.robots.leap_hand import LeapHand
from lerobot_get.robots.twin_camera import LeapTwinCamera, LeapTwinCameraConfig  # LeRobot finds the camera here

__all__ = ["LeapHand", "LeapHandConfig", "LeapTwinCamera", "LeapTwinCameraConfig"]
