"""lerobot_get: GET-Zero (graph embodiment transformer) for LEAP hand variants, as a LeRobot plugin.

Pipeline, data flowing one way: ``hand_configs/`` -> ``hands`` -> ``conventions`` / ``session`` -> ``sim``
-> ``experts`` -> ``datasets`` -> ``policies`` -> ``eval`` / ``robots`` -> ``cli``. A stage never imports
a later one (``tests/test_layering.py`` checks it); below them all, ``paths``, ``errors`` (one base error,
a subclass per stage) and ``files`` (atomic writes). ``conventions`` holds what every later stage shares
(16 motor-id slots, control period, action scale, gait clock, demo schema keys); ``session`` the hand a
robot attached for GET's processors.
"""

import os
import sys

# Offscreen rendering (hand pictures, env videos) on headless Linux goes through EGL; MuJoCo reads
# this when it is first imported, so it is set here, before any stage imports mujoco.
if sys.platform.startswith("linux") and "DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
