"""The task's conventions, shared by the simulator, the demo datasets, the policy and the robot.

One small module of constants and the few functions that define them (after MuJoCo Playground's
``leap_hand_constants.py``), so no stage reaches into another for them: 16 fixed slots, one per LEAP
motor id ("0".."15"), whatever the hand; the 20 Hz control step; how a delta action moves the PD
target; the gait clock; the task's description; the demo schema's feature keys and shapes.
Depends only on ``lerobot_get.hands``, ``lerobot_get.errors`` and numpy.
"""

from __future__ import annotations

import numpy as np

from lerobot_get.errors import ActionError
from lerobot_get.hands.base import MOTOR_IDS
from lerobot_get.hands.spec import Hand

SLOTS = len(MOTOR_IDS)  # one per LEAP motor id, in MOTOR_IDS order
CONTROL_DT = 0.05  # s, 20 Hz
FPS = round(1 / CONTROL_DT)  # control steps (dataset frames) per second
ACTION_SCALE = 1 / 24  # rad of PD-target change per unit action per control step (GET-Zero, LEAP)
PHASE_PERIOD_S = 2.0  # s, period of the gait clock (observation.phase)

TASK_DESCRIPTION = "Rotate the cube counter-clockwise about the vertical axis with the fingers."
ROBOT_TYPE = "leap_hand"

# The demo schema: each observation feature's LeRobot key and per-frame shape (float32), in the
# datasets' order, then the action. The gym env's observation keys are these without "observation."
# ("observation.state" is the env's ``agent_pos``).
OBSERVATION_FEATURES: dict[str, tuple[int, ...]] = {
    "observation.state": (SLOTS,),       # joint angle, rad
    "observation.pd_target": (SLOTS,),   # PD target, rad
    "observation.phase": (2,),           # sin, cos of the gait clock
    "observation.joint_mask": (SLOTS,),  # 1 where the hand has that motor
    "observation.hand_index": (1,),      # lerobot_get.hands.hand_code of the hand
}
ACTION = "action"
ACTION_SHAPE = (SLOTS,)  # delta PD target per slot, in [-1, 1]
ENV_KEYS: dict[str, str] = {  # gym env observation key -> demo schema key
    "agent_pos": "observation.state", "pd_target": "observation.pd_target", "phase": "observation.phase",
    "joint_mask": "observation.joint_mask", "hand_index": "observation.hand_index",
}


def slot_index(hand: Hand) -> np.ndarray:
    """Where each of the hand's joints sits among the 16 slots.

    Args:
        hand: the hand; its joints are named by LEAP motor id ("0".."15").

    Returns:
        (joints,) int array: the slot (index into ``MOTOR_IDS``) of each joint, in ``hand.joint_names`` order.
    """
    return np.array([MOTOR_IDS.index(j) for j in hand.joint_names])


def to_slots(values, slots: np.ndarray) -> np.ndarray:
    """Spread per-joint values over the 16 motor-id slots.

    Args:
        values: (..., joints) values in the hand's joint order (angles in rad, actions, ...).
        slots: (joints,) the hand's :func:`slot_index`.

    Returns:
        (..., 16) float32, the values in their motors' slots and 0 in the slots the hand lacks.
    """
    values = np.asarray(values)
    out = np.zeros((*values.shape[:-1], SLOTS), dtype=np.float32)
    out[..., slots] = values
    return out


def from_slots(values, slots: np.ndarray) -> np.ndarray:
    """Take a hand's joints out of the 16 motor-id slots (the inverse of :func:`to_slots`).

    Args:
        values: (..., 16) per-slot values.
        slots: (joints,) the hand's :func:`slot_index`.

    Returns:
        (..., joints) in the hand's joint order, the dtype of ``values``.
    """
    return np.asarray(values)[..., slots]


def next_target(target: np.ndarray, action: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The PD target after one delta action: ``clip(target + a / 24, limits)``, ``a`` clipped to [-1, 1].

    The one place a policy's delta action becomes an absolute joint target: the simulator steps
    with it and the GET processor uses it for a real (or twin) LEAP hand. A NaN or inf in the action
    is an error, never a zero: a zeroed NaN would score as a still hand and hold the real one in place
    while its policy is broken.

    Args:
        target: (..., joints) current PD targets, rad.
        action: (..., joints) delta actions, unitless (1 = 1/24 rad); must be finite.
        lower, upper: (joints,) joint limits, rad.

    Returns:
        (..., joints) the new PD targets, rad, within the limits.

    Raises:
        ActionError: ``action`` holds a NaN or inf.
    """
    action = np.asarray(action)
    finite = np.isfinite(action)
    if not finite.all():
        bad = np.argwhere(~finite)
        raise ActionError(f"the policy's action is not finite ({len(bad)} of {action.size} values NaN or inf, "
                          f"first {action[tuple(bad[0])]} at index {tuple(int(i) for i in bad[0])}): "
                          "no target was made from it")
    return np.clip(target + np.clip(action, -1.0, 1.0) * ACTION_SCALE, lower, upper)


def gait_phase(steps: np.ndarray, period: float) -> np.ndarray:
    """The gait clock (``observation.phase``) after some control steps of an episode.

    Args:
        steps: control steps since the episode began, any shape (flattened to n values).
        period: the clock's period, s (``PHASE_PERIOD_S``).

    Returns:
        (n, 2) float64: sin and cos of 2π · steps · ``CONTROL_DT`` / period.
    """
    angle = 2 * np.pi * np.asarray(steps, dtype=np.float64).reshape(-1) * CONTROL_DT / period
    return np.stack([np.sin(angle), np.cos(angle)], axis=1)
