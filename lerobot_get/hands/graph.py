"""The embodiment graph GET attends with (GET-Zero Sec. III-B).

Nodes are joints. Two joints are adjacent if they share a parent link (so all palm-mounted joints
form a clique) or the child link of one is the parent link of the other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import shortest_path
from trimesh.transformations import euler_from_matrix

from lerobot_get.hands.kinematics import rpy_matrix
from lerobot_get.hands.spec import Hand


@dataclass(frozen=True)
class EmbodimentGraph:
    """A hand's embodiment graph, (n, n) matrices in the order of ``hand.joints`` (n = ``hand.dof``).

    Args:
        adjacency: bool, symmetric, False on the diagonal (:func:`adjacency`).
        spd: int64 hop distance, 0 on the diagonal.
        parent_distance: int64; ``[i, j] = k > 0`` iff joint i is an ancestor of joint j, k hops apart
            along the chain, else 0.
        child_distance: int64, ``parent_distance.T``.
    """

    adjacency: np.ndarray
    spd: np.ndarray
    parent_distance: np.ndarray
    child_distance: np.ndarray


def adjacency(hand: Hand) -> np.ndarray:
    """Which joints are neighbours: they share a parent link, or one's child link is the other's parent.

    Args:
        hand: the hand.

    Returns:
        (n, n) bool, n = ``hand.dof`` in the order of ``hand.joints``; symmetric, False on the diagonal.
    """
    parents = [j.parent_link for j in hand.joints]
    childs = [j.child_link for j in hand.joints]
    n = hand.dof
    adj = np.zeros((n, n), dtype=bool)
    for i in range(n):
        for k in range(n):
            if i != k and (parents[i] == parents[k] or childs[i] == parents[k] or childs[k] == parents[i]):
                adj[i, k] = True
    return adj


def embodiment_graph(hand: Hand) -> EmbodimentGraph:
    """The graph GET attends with.

    Args:
        hand: the hand.

    Returns:
        Its :class:`EmbodimentGraph`: adjacency (n, n) bool; spd, parent_distance and child_distance (n, n)
        int64 hop counts in the order of ``hand.joints``.

    Raises:
        ValueError: the joint graph is not connected.
    """
    adj = adjacency(hand)
    spd = shortest_path(adj.astype(float), unweighted=True, directed=False)
    if not np.isfinite(spd).all():
        raise ValueError(f"hand {hand.id}: joint graph is not connected")
    spd = spd.astype(np.int64)
    parent = np.zeros_like(spd)
    for j, joint in enumerate(hand.joints):
        ancestor = hand.parent_joint(joint.name)
        while ancestor is not None:
            i = hand.index(ancestor)
            parent[i, j] = spd[i, j]
            ancestor = hand.parent_joint(ancestor)
    return EmbodimentGraph(adj, spd, parent, parent.T.copy())


def joint_features(hand: Hand) -> np.ndarray:
    """The fixed per-joint features GET's tokens carry: each joint's origin relative to its parent link.

    The rpy is re-derived from the origin's rotation matrix (as GET-Zero's tokenizer does with
    trimesh), so two descriptions of the same frame, e.g. a spec and its exported URDF, give the
    same token even where the written angles differ (gimbal lock at pitch +-pi/2).

    Args:
        hand: the hand.

    Returns:
        (n, 6) float64, n = ``hand.dof`` in the order of ``hand.joints``: origin xyz (m), then rpy (rad).
    """
    rows = []
    for j in hand.joints:
        transform = np.eye(4)
        transform[:3, :3] = rpy_matrix(j.origin_rpy)
        rows.append(list(j.origin_xyz) + list(euler_from_matrix(transform, "sxyz")))
    return np.array(rows)
