"""``HandBackend``: what :class:`~lerobot_get.robots.leap_hand.LeapHand` drives, the real motors or the twin.

``LeapHand`` picks one at construction (``--robot.backend``: ``real`` is
:class:`~lerobot_get.robots.dynamixel_backend.DynamixelBackend`, ``sim`` is
:class:`~lerobot_get.robots.twin_backend.TwinBackend`) and keeps for itself what both share: the
LeRobot interface, the target check (every joint given, finite, inside the joint limits), the
control-rate guard and the cameras.
"""

from __future__ import annotations

import abc

from lerobot.cameras import Camera


class HandBackend(abc.ABC):
    """One LEAP hand's joints, read and driven in the simulator's joint angles (rad).

    A backend's joint readings and targets are keyed by LeRobot feature name (``<joint>.pos``, and
    ``<joint>.vel`` / ``<joint>.current`` where the robot's config asks for them). The order of use:
    ``prepare(cameras)``, the cameras connect, ``connect(calibrate)``, then ``read_joints`` /
    ``send_targets`` once a frame, ``disconnect``.
    """

    @property
    @abc.abstractmethod
    def is_connected(self) -> bool:
        """Whether the hand can be read and driven now."""

    @property
    @abc.abstractmethod
    def is_calibrated(self) -> bool:
        """Whether the hand's angles mean the simulator's (always, on the twin)."""

    @abc.abstractmethod
    def prepare(self, cameras: dict[str, Camera]) -> None:
        """What the robot's cameras need before they connect; nothing reaches a motor.

        Args:
            cameras: the robot's cameras by name, not yet connected.
        """

    @abc.abstractmethod
    def connect(self, calibrate: bool) -> None:
        """After the cameras have connected: the hand ready to be driven.

        Args:
            calibrate: home the hand when no calibration is stored (else it is used as it is).
        """

    @abc.abstractmethod
    def calibrate(self) -> None:
        """Home the hand so that its angles are the simulator's, and store the calibration."""

    @abc.abstractmethod
    def configure(self) -> None:
        """Apply the robot config's control settings (modes, gains, current limit) to the hand."""

    @abc.abstractmethod
    def setup_motors(self) -> None:
        """``lerobot-setup-motors``: give each motor its id and the hand's baud rate."""

    @abc.abstractmethod
    def read_joints(self) -> dict[str, float]:
        """The hand's present state, one frame.

        Returns:
            ``<joint>.pos`` (rad) for every joint in the hand's order, then ``<joint>.vel`` (rad/s) and
            ``<joint>.current`` (mA) where the config reads them.
        """

    @abc.abstractmethod
    def send_targets(self, goal: dict[str, float]) -> dict[str, float]:
        """Drive the hand toward ``goal``.

        Args:
            goal: joint -> absolute target (rad), every joint of the hand, finite and inside its limits
                (``LeapHand`` checks this before calling).

        Returns:
            ``<joint>.pos`` -> the target (rad) the hand was actually given, after the backend's own clamps.
        """

    @abc.abstractmethod
    def disconnect(self) -> None:
        """Leave the hand safe (the motors limp, the twin closed); also after a failed connect."""
