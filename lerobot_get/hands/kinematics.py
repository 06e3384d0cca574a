"""Batched forward kinematics: every joint frame in the base (palm_lower) frame.

yourdfpy computes one configuration at a time; the self-model targets need millions, so this
chains the same URDF transforms (origin xyz/rpy, then rotation about the axis) in numpy over a batch.
"""

from __future__ import annotations

import numpy as np

from lerobot_get.errors import HandError
from lerobot_get.hands.spec import Hand

LIMIT_SLACK = 1e-6  # rad: an angle this close outside a limit (float32 rounding of the limit) still counts as in


def rpy_matrix(rpy) -> np.ndarray:
    """URDF convention: R = Rz(yaw) @ Ry(pitch) @ Rx(roll).

    Args:
        rpy: (roll, pitch, yaw) in rad, any 3-sequence of floats.

    Returns:
        (3, 3) rotation matrix, float64.
    """
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def _axis_rotation(axis: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rodrigues: (..., 3, 3) rotations by angles q about a unit axis."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    s, c = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def joint_frames(hand: Hand, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (..., n, 3, 3) and positions (..., n, 3) of each joint's frame (= its child link frame).

    Args:
        hand: the hand whose joints chain the transforms.
        q: (..., n) joint angles in rad, n = ``hand.dof``, in the order of ``hand.joints``; any leading batch
            shape.

    Returns:
        ``(rot, pos)``: rot (..., n, 3, 3) rotation matrices and pos (..., n, 3) positions in metres, both in
        the base (``palm_lower``) frame, float64.

    Raises:
        ValueError: the last dimension of ``q`` is not ``hand.dof``.
        HandError: an angle is outside its joint's limits (by more than ``LIMIT_SLACK``).
    """
    q = np.asarray(q, dtype=float)
    if q.shape[-1] != hand.dof:
        raise ValueError(f"hand {hand.id} has {hand.dof} joints, got q with last dimension {q.shape[-1]}")
    outside = (q < hand.lower - LIMIT_SLACK) | (q > hand.upper + LIMIT_SLACK)
    if outside.any():
        first = tuple(np.argwhere(outside)[0])
        j = hand.joints[first[-1]]
        raise HandError(f"hand {hand.id}: joint {j.name} angle {q[first]:g} rad is outside its limits "
                        f"[{j.lower:.3f}, {j.upper:.3f}]")
    batch = q.shape[:-1]
    rot = np.empty(batch + (hand.dof, 3, 3))
    pos = np.empty(batch + (hand.dof, 3))
    link_rot = {hand.base_link: np.broadcast_to(np.eye(3), batch + (3, 3))}
    link_pos = {hand.base_link: np.zeros(batch + (3,))}
    for name in hand.dfs_order:  # parents come before children in DFS order
        i = hand.index(name)
        j = hand.joints[i]
        r_parent, p_parent = link_rot[j.parent_link], link_pos[j.parent_link]
        r_origin = r_parent @ rpy_matrix(j.origin_rpy)
        pos[..., i, :] = p_parent + r_parent @ np.asarray(j.origin_xyz)
        rot[..., i, :, :] = r_origin @ _axis_rotation(np.asarray(j.axis), q[..., i])
        link_rot[j.child_link], link_pos[j.child_link] = rot[..., i, :, :], pos[..., i, :]
    return rot, pos


def joint_positions(hand: Hand, q: np.ndarray) -> np.ndarray:
    """Each joint frame's origin in the palm frame (GET's self-model target).

    Args:
        hand: the hand.
        q: (..., n) joint angles in rad in the order of ``hand.joints``, within their limits.

    Returns:
        (..., n, 3) positions in metres, float64.
    """
    return joint_frames(hand, q)[1]
