"""Expert demonstrations as LeRobot v3.0 datasets: one schema for every hand, embodiments carried along.

``schema`` is the per-frame layout (16 motor-id slots, the gym env's keys), ``embodiments`` the
per-episode hand metadata stored in ``meta/embodiments.json``, ``collect`` the resumable expert
rollouts, ``merge`` combining datasets and publishing them to the Hub.
"""

from lerobot_get.conventions import FPS, ROBOT_TYPE
from lerobot_get.datasets.embodiments import (
    DemoEmbodiments,
    DemoError,
    read_embodiments,
)
from lerobot_get.datasets.schema import FEATURES

__all__ = ["FEATURES", "FPS", "ROBOT_TYPE", "DemoEmbodiments", "DemoError", "read_embodiments"]
