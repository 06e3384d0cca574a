"""The checks that make a set of joints and links a LEAP-derived hand (:func:`check_parts`), which
:func:`lerobot_get.hands.spec.hand_from_parts` runs on every hand before building it."""

from __future__ import annotations

import math

import numpy as np

from lerobot_get.errors import HandError
from lerobot_get.hands.base import MOTOR_IDS, base_hand

JOINT_LIMIT_RAD = math.pi
"""Every joint limit lies strictly inside (-JOINT_LIMIT_RAD, +JOINT_LIMIT_RAD) rad.

A LEAP motor reads angle = joint angle + pi, homed so the flat open hand (0 rad) is 2048 ticks, the
middle of the single turn 0..4095 ticks. Joint angles in (-pi, pi) are that one turn around the
calibrated zero. In current-based position mode the motor follows multi-turn goals (it ignores its
own position limits), so a limit outside that turn would let a target wind a finger turns past its
stop; the twin (MuJoCo joint range) and the real hand (goal clamp) both use these same limits.
"""

MAX_JOINT_OFFSET_M = 0.25
"""A joint's distance from its parent link's frame, at most (m). The family's longest is 0.073 m; a far
larger link (a 1 km typo) makes MuJoCo's steps unstable, so it is refused with the description."""


def check_parts(hand_id: str, joints: list, links: list) -> list[str]:
    """Check that ``joints`` and ``links`` make a LEAP-derived hand (the rules:
    :func:`~lerobot_get.hands.spec.hand_from_parts`).

    Args:
        hand_id: the hand's id or name, for messages.
        joints: its :class:`~lerobot_get.hands.spec.Joint` list, any order.
        links: its :class:`~lerobot_get.hands.spec.Link` list, the base link among them.

    Returns:
        The joint names in DFS order (finger by finger: index, thumb, middle, ring, each from the palm out).

    Raises:
        HandError: the first check that fails, in one line naming the joint or link.
    """
    base = base_hand()
    if not joints:
        raise HandError(f"hand {hand_id!r} has no joint at all")
    _unique([j.name for j in joints], "joint")
    _unique([link.name for link in links], "link")
    link_names = {link.name for link in links}
    if base.base_link not in link_names:
        raise HandError(f"hand {hand_id!r} has no base link {base.base_link!r}")
    for link in links:
        kind, _, extended = base.kind_of_link(link.name)
        if kind != link.kind or extended != link.extended:
            raise HandError(f"link {link.name!r} is declared as kind {link.kind!r} (extended={link.extended}) "
                            f"but its name says {kind!r} (extended={extended})")
        if extended and kind not in base.extendable:
            raise HandError(f"link {link.name!r}: {kind} cannot be extended (only {', '.join(base.extendable)})")

    children: dict[str, list] = {}  # link -> the joints (spec.Joint) it carries
    parent_of: dict[str, str] = {}
    for j in joints:
        if j.name not in MOTOR_IDS:
            raise HandError(f"joint {j.name!r} is not a LEAP motor id (joints are named '0'..'15')")
        for end in (j.parent_link, j.child_link):
            if end not in link_names:
                raise HandError(f"joint {j.name!r} refers to unknown link {end!r}")
        if j.child_link == base.base_link:
            raise HandError(f"joint {j.name!r} has the base link {base.base_link!r} as child")
        if j.child_link in parent_of:
            raise HandError(f"link {j.child_link!r} is the child of two joints "
                            f"({parent_of[j.child_link]!r} and {j.name!r})")
        if not (math.isfinite(j.lower) and math.isfinite(j.upper)):
            raise HandError(f"joint {j.name!r} has a non-finite limit [{j.lower}, {j.upper}] rad")
        if not j.lower < j.upper:
            raise HandError(f"joint {j.name!r} has lower limit {j.lower} not below upper limit {j.upper}")
        if not (-JOINT_LIMIT_RAD < j.lower and j.upper < JOINT_LIMIT_RAD):
            raise HandError(f"joint {j.name!r} limits [{j.lower}, {j.upper}] rad leave the motor's one turn "
                            f"around its calibrated zero (-pi, +pi); a LEAP joint must stay inside it")
        if not all(math.isfinite(v) for v in (*j.origin_xyz, *j.origin_rpy, *j.axis)):
            raise HandError(f"joint {j.name!r} has a non-finite origin or axis "
                            f"(xyz {list(j.origin_xyz)}, rpy {list(j.origin_rpy)}, axis {list(j.axis)})")
        if not np.linalg.norm(j.origin_xyz) <= MAX_JOINT_OFFSET_M:
            raise HandError(f"joint {j.name!r} sits {np.linalg.norm(j.origin_xyz):.3g} m from its parent link's "
                            f"frame; a LEAP-derived link is at most {MAX_JOINT_OFFSET_M} m long")
        if not np.linalg.norm(j.axis) > 1e-9:
            raise HandError(f"joint {j.name!r} has a zero axis")
        finger = base.finger_of_joint(j.name)
        _, link_finger, _ = base.kind_of_link(j.child_link)
        if link_finger != finger:
            raise HandError(f"joint {j.name!r} drives a {finger}-finger motor "
                            f"but moves link {j.child_link!r} of the {link_finger} finger")
        parent_of[j.child_link] = j.name
        children.setdefault(j.parent_link, []).append(j)

    # Walk the tree from the palm: it must reach every link once (no cycle, nothing dangling).
    reached, stack = {base.base_link}, [base.base_link]
    while stack:
        for j in children.get(stack.pop(), []):
            if j.child_link in reached:
                raise HandError(f"joint {j.name!r} closes a cycle at link {j.child_link!r}")
            reached.add(j.child_link)
            stack.append(j.child_link)
    unreached = sorted(link_names - reached)
    if unreached:
        raise HandError(f"hand {hand_id!r}: link(s) {', '.join(unreached)} not connected to {base.base_link} "
                        "(a cycle or a gap in a finger)")

    dfs = []
    for finger in base.fingers:
        link = base.base_link
        while True:
            nxt = [j for j in children.get(link, []) if base.finger_of_joint(j.name) == finger]
            if not nxt:
                break
            if len(nxt) > 1:
                raise HandError(f"link {link!r} branches into joints {', '.join(j.name for j in nxt)}: "
                                "a finger must be a chain")
            dfs.append(nxt[0].name)
            link = nxt[0].child_link

    return dfs


def _unique(names: list[str], what: str) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise HandError(f"duplicate {what} name {n!r}")
        seen.add(n)
