"""The control-rate guard: a LEAP hand driven (or recorded) at another rate than the one it was set up for.

GET's phase clock (a 2 s period counted in steps) and its action step (target += action / 24 per step)
assume 20 Hz, and so do the demo datasets GET trains on. LeRobot's loops (``lerobot-rollout`` defaults to
``--fps=30``, ``lerobot-record`` takes ``--dataset.fps``) never tell the robot their rate, so the robot
measures it: the median interval between its observations over a window of frames, which ignores the odd
pause (an episode reset, loading a policy) and a late frame.
"""

from __future__ import annotations

import math
import time
from collections import deque

from lerobot_get.errors import RobotError

WINDOW = 10  # frames: a wrong rate is refused within half a second at 20 Hz
TOLERANCE = 1.25  # a measured rate within [expected / 1.25, expected * 1.25] is the expected one


class ControlRateGuard:
    """Refuses a control loop whose measured rate is not ``expected_hz``.

    Args:
        expected_hz: the rate (Hz) the loop must run at, e.g. the robot's ``control_rate_hz``.
        override_flag: the flag that sets ``expected_hz``, named in the error (e.g. ``--robot.control_rate_hz``).
    """

    def __init__(self, expected_hz: float, override_flag: str):
        self.expected_hz = float(expected_hz)
        self.override_flag = override_flag
        self.reset()

    def reset(self) -> None:
        """Forget the frames counted so far (a new loop: nothing is refused before a full window)."""
        self._last: float | None = None
        self._intervals: deque[float] = deque(maxlen=WINDOW)

    def measured_hz(self) -> float | None:
        """The loop's rate from the median interval between the last ``WINDOW`` frames.

        Returns:
            The rate, Hz, or None before a full window of frames.
        """
        if len(self._intervals) < WINDOW:
            return None
        return 1.0 / max(sorted(self._intervals)[WINDOW // 2], 1e-9)

    def tick(self, now: float | None = None) -> None:
        """Count one frame of the loop.

        Args:
            now: when the frame came, s (default ``time.perf_counter()``, a monotonic clock).

        Raises:
            RobotError: once a full window's rate is outside the tolerance of ``expected_hz``.
        """
        now = time.perf_counter() if now is None else now
        if self._last is not None:
            self._intervals.append(now - self._last)
        self._last = now
        rate = self.measured_hz()
        if rate is not None and abs(math.log(rate / self.expected_hz)) > math.log(TOLERANCE):
            raise RobotError(f"the control loop runs at {rate:.1f} Hz but this LEAP hand is set up for "
                             f"{self.expected_hz:g} Hz (GET's phase clock and action step, and its demo datasets): "
                             f"run the loop at {self.expected_hz:g} Hz (--fps / --dataset.fps), or pass "
                             f"{self.override_flag}={rate:.0f} to drive it at {rate:.0f} Hz on purpose")
