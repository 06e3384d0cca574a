"""``TwinBackend``: ``--robot.backend=sim``, the LEAP hand's MuJoCo twin in place of its motors.

The twin is the simulator's own cube-rotation task (one env, the real cube's size, no randomisation,
no auto-reset), built when the robot connects, so a policy or a recording runs on it as on the hand.
Targets move toward the goal at the policy's action step (at most ``ACTION_SCALE`` rad a step);
``type: leap_twin`` cameras render this scene.
"""

from __future__ import annotations

import numpy as np
from lerobot.cameras import Camera

from lerobot_get.conventions import ACTION_SCALE
from lerobot_get.hands.spec import Hand
from lerobot_get.robots.config_leap_hand import LeapHandConfig
from lerobot_get.robots.hand_backend import HandBackend
from lerobot_get.robots.twin_camera import LeapTwinCamera
from lerobot_get.sim.task import CubeRotation, Randomization, TaskConfig


class TwinBackend(HandBackend):
    """The MuJoCo twin of one LEAP hand variant (``twin`` while connected, else None).

    Args:
        config: the robot's config (``physics``, ``read_velocity``).
        hand: the variant the twin is built from.
    """

    def __init__(self, config: LeapHandConfig, hand: Hand):
        self.config = config
        self.hand = hand
        self.joints = hand.joint_names
        self.twin: CubeRotation | None = None

    @property
    def is_connected(self) -> bool:
        """Whether the twin's scene is built."""
        return self.twin is not None

    @property
    def is_calibrated(self) -> bool:
        """Always: the twin's angles are the simulator's."""
        return True

    def prepare(self, cameras: dict[str, Camera]) -> None:
        """The twin's scene, built now because its ``leap_twin`` cameras render it as they connect.

        Args:
            cameras: the robot's cameras; each ``leap_twin`` one is attached to the twin.
        """
        from lerobot_get.sim.grasps import load_grasps

        config = TaskConfig(physics=self.config.physics, randomization=Randomization(enabled=False, pushes=False))
        self.twin = CubeRotation(self.hand, load_grasps(self.hand, self.config.physics, threads=1, progress=False),
                                 1, config, threads=1, auto_reset=False)
        for camera in cameras.values():
            if isinstance(camera, LeapTwinCamera):
                camera.attach(self.twin)

    def connect(self, calibrate: bool) -> None:
        """Nothing more: the scene is up since :meth:`prepare`.

        Args:
            calibrate: unused (the twin needs no calibration).
        """
        pass  # the scene is up since prepare

    def calibrate(self) -> None:
        """Nothing to home; says so."""
        print("the sim twin needs no calibration")

    def configure(self) -> None:
        """Nothing: the twin's actuators are the simulator's."""
        pass

    def setup_motors(self) -> None:
        """No motors to set up; says so."""
        print("the sim twin has no motors to set up")

    def read_joints(self) -> dict[str, float]:
        """The twin's present state.

        Returns:
            ``<joint>.pos`` (rad) for every joint, then ``<joint>.vel`` (rad/s) with ``read_velocity``.
        """
        obs = {f"{j}.pos": float(q) for j, q in zip(self.joints, self.twin.q[0], strict=True)}
        if self.config.read_velocity:
            obs |= {f"{j}.vel": float(v) for j, v in zip(self.joints, self.twin.qd[0], strict=True)}
        return obs

    def send_targets(self, goal: dict[str, float]) -> dict[str, float]:
        """One simulator step (50 ms) toward ``goal``: the PD target moves by at most ``ACTION_SCALE`` rad per joint.

        Args:
            goal: joint -> absolute target, rad, every joint, finite and inside its limits.

        Returns:
            ``<joint>.pos`` -> the twin's PD target after the step, rad.
        """
        target = np.array([goal[j] for j in self.joints])
        self.twin.step(np.clip((target - self.twin.target[0]) / ACTION_SCALE, -1, 1)[None])
        return {f"{j}.pos": float(t) for j, t in zip(self.joints, self.twin.target[0], strict=True)}

    def disconnect(self) -> None:
        """Close the twin's simulator (again: nothing)."""
        if self.twin is not None:
            self.twin.close()
            self.twin = None
