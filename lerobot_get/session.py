"""The hand a process's robot frames belong to, and its control state between observation and action.

A ``leap_hand`` robot calls :func:`attach_hand` when it connects (and :func:`detach_hand` when it
disconnects); GET's robot processor steps (``lerobot_get.policies.get.processor_get``) read
:func:`current_session` to turn the robot's joint angles into the demo schema and the policy's delta
action into the hand's absolute targets. Below both, so neither imports the other. Depends only on
``lerobot_get.hands``, ``lerobot_get.conventions`` and numpy.
"""

from __future__ import annotations

import numpy as np

from lerobot_get.conventions import PHASE_PERIOD_S, SLOTS, from_slots, gait_phase, next_target, slot_index
from lerobot_get.hands import HandError
from lerobot_get.hands.spec import Hand


class HandSession:
    """One hand's control state between a robot observation and the action that answers it."""

    def __init__(self, hand: Hand):
        self.hand = hand
        self.slots = slot_index(hand)
        self.phase_period = PHASE_PERIOD_S
        self.reset()

    def reset(self) -> None:
        self.steps = 0
        self.target: np.ndarray | None = None  # an episode starts with the PD target at the hand's pose
        self.awaiting_action = False

    def observe(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A robot's ``observation.state`` -> (joints,) angles, (joints,) PD target, (1, 2) phase."""
        q = np.asarray(state, dtype=np.float64).reshape(-1)
        n = len(self.slots)
        if q.size not in (n, 2 * n):  # angles, or angles then velocities (a leap_hand with read_velocity)
            raise HandError(f"observation.state has {q.size} values but hand {self.hand.id} has "
                            f"{n} joints ({', '.join(self.hand.joint_names)})")
        q = q[:n]
        if self.target is None:
            self.target = np.clip(q, self.hand.lower, self.hand.upper)
        phase = gait_phase(self.steps, self.phase_period)
        self.steps += 1
        self.awaiting_action = True
        return q, self.target, phase

    def act(self, action: np.ndarray) -> np.ndarray:
        """(1, 16) delta actions -> (joints,) absolute targets (rad) in the hand's joint order."""
        delta = from_slots(np.asarray(action, dtype=np.float64).reshape(-1, SLOTS)[-1], self.slots)
        self.target = next_target(self.target, delta, self.hand.lower, self.hand.upper)
        self.awaiting_action = False
        return self.target


_session: HandSession | None = None


def attach_hand(hand: Hand) -> HandSession:
    """Make ``hand`` the one robot frames in this process belong to (a fresh episode)."""
    global _session
    _session = HandSession(hand)
    return _session


def detach_hand(hand: Hand) -> None:
    global _session
    if _session is not None and _session.hand.id == hand.id:
        _session = None


def current_session() -> HandSession | None:
    """The attached hand's session, or None when no hand is attached."""
    return _session
