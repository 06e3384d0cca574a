"""The frame layout every demo dataset shares: the gym env's observation keys, 16 motor-id slots.

Stored per frame (all float32): joint angles (rad), PD targets (rad), phase (sin, cos), the joint
mask and the hand's code. Per-hand constants the policy needs (graph matrices, joint origins) are
not stored per frame: ``observation.hand_index`` names the hand and its full description lives once
per dataset in ``meta/embodiments.json``. The mask and the code are constant within an episode and
cost almost nothing in parquet (dictionary + run-length encoding).
"""

from __future__ import annotations

import numpy as np

from lerobot_get.conventions import ACTION, OBSERVATION_FEATURES
from lerobot_get.hands.base import MOTOR_IDS


def _slots(suffix: str) -> list[str]:
    return [f"{motor}.{suffix}" for motor in MOTOR_IDS]


def _float(names: list[str]) -> dict:
    return {"dtype": "float32", "shape": (len(names),), "names": names}


_NAMES: dict[str, list[str]] = {
    "observation.state": _slots("pos"),            # joint angle, rad (the real hand's `<joint>.pos`)
    "observation.pd_target": _slots("target"),     # PD target, rad
    "observation.phase": ["phase.sin", "phase.cos"],  # 2 s gait clock
    "observation.joint_mask": _slots("present"),   # 1 where the hand has that motor
    "observation.hand_index": ["hand_index"],      # lerobot_get.hands.hand_code of the hand
    ACTION: _slots("delta"),                       # expert action in [-1, 1]: target += action / 24
}
# lerobot_get.conventions' features, in their order, with a name for each value.
FEATURES: dict[str, dict] = {key: _float(_NAMES[key]) for key in (*OBSERVATION_FEATURES, ACTION)}


def schema_problems(features: dict) -> list[str]:
    """What differs between a dataset's features and the schema.

    Args:
        features: ``meta/info.json``'s ``features`` (key -> ``{"dtype", "shape", "names"}``).

    Returns:
        One line per mismatch (missing key, dtype, shape or names); empty when it matches.
    """
    problems = []
    for key, want in FEATURES.items():
        have = features.get(key)
        if have is None:
            problems.append(f"feature {key!r} is missing")
            continue
        if have.get("dtype") != want["dtype"]:
            problems.append(f"feature {key!r} has dtype {have.get('dtype')!r}, expected {want['dtype']!r}")
        if tuple(have.get("shape", ())) != want["shape"]:
            problems.append(f"feature {key!r} has shape {tuple(have.get('shape', ()))}, expected {want['shape']}")
        elif have.get("names") != want["names"]:
            problems.append(f"feature {key!r} has names {have.get('names')}, expected {want['names']}")
    return problems


def empty_frames(length: int) -> dict[str, np.ndarray]:
    """Zero-filled arrays for ``length`` frames of every schema feature.

    Args:
        length: number of frames.

    Returns:
        feature key -> float32 array (length, *shape): (length, 16) for the per-motor features
        (``observation.state``, ``observation.pd_target``, ``observation.joint_mask``, ``action``),
        (length, 2) for ``observation.phase``, (length, 1) for ``observation.hand_index``.
    """
    return {key: np.zeros((length, *f["shape"]), dtype=np.float32) for key, f in FEATURES.items()}
