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
    """One hand's control state between a robot observation and the action that answers it.

    Holds the episode's step count (the gait clock), the PD target the delta actions move (rad, in the
    hand's joint order; None until the first observation sets it to the hand's pose) and whether an
    observation still awaits its action.

    Args:
        hand: the hand the robot's frames belong to.
    """

    def __init__(self, hand: Hand):
        self.hand = hand
        self.slots = slot_index(hand)
        self.phase_period = PHASE_PERIOD_S
        self.reset()

    def reset(self) -> None:
        """Start a new episode: step 0, no PD target yet (the next observation sets it), no action due."""
        self.steps = 0
        self.target: np.ndarray | None = None  # an episode starts with the PD target at the hand's pose
        self.awaiting_action = False

    def observe(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Read one robot observation and advance the gait clock by one control step.

        Args:
            state: the robot's ``observation.state``: (joints,) joint angles in rad in the hand's joint
                order, or (2 * joints,) angles then velocities (rad/s; a ``leap_hand`` with
                ``read_velocity``), of which the velocities are dropped.

        Returns:
            (joints,) angles (rad), (joints,) PD target (rad; on an episode's first observation the
            angles clipped to the joint limits), and (1, 2) sin, cos of the gait clock.

        Raises:
            HandError: ``state`` has neither ``joints`` nor ``2 * joints`` values.
        """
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
        """Turn the policy's delta action into the hand's next absolute PD target.

        Args:
            action: (16,) or (n, 16) delta actions per motor-id slot in [-1, 1] (1 = 1/24 rad); of
                (n, 16) the last row is taken.

        Returns:
            (joints,) the new PD targets, rad, within the joint limits, in the hand's joint order.

        Raises:
            ActionError: the action holds a NaN or inf.
        """
        delta = from_slots(np.asarray(action, dtype=np.float64).reshape(-1, SLOTS)[-1], self.slots)
        self.target = next_target(self.target, delta, self.hand.lower, self.hand.upper)
        self.awaiting_action = False
        return self.target


_session: HandSession | None = None


def attach_hand(hand: Hand) -> HandSession:
    """Make ``hand`` the one robot frames in this process belong to (a fresh episode).

    Args:
        hand: the connected robot's hand.

    Returns:
        The new :class:`HandSession`, now :func:`current_session`.
    """
    global _session
    _session = HandSession(hand)
    return _session


def detach_hand(hand: Hand) -> None:
    """Forget the attached session if it is ``hand``'s (another hand attached since stays attached).

    Args:
        hand: the disconnecting robot's hand.
    """
    global _session
    if _session is not None and _session.hand.id == hand.id:
        _session = None


def current_session() -> HandSession | None:
    """The session of the hand this process's robot frames belong to.

    Returns:
        The attached :class:`HandSession`, or None when no hand is attached.
    """
    return _session
