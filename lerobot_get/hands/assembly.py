"""Assemble a hand from the LEAP v1 parts each finger keeps: the GET-Zero variants and user YAML hands."""

from __future__ import annotations

import numpy as np

from lerobot_get.errors import HandError
from lerobot_get.hands.base import LONG, base_hand
from lerobot_get.hands.spec import Hand, Joint, Link, hand_from_parts


def assemble(hand_id: str, chains: dict[str, list[str]], extended: set[str], description: str = "") -> Hand:
    """Build a hand from the link kinds each finger keeps and the (suffixed) names of extended links.

    A joint leaving link P is the original joint whose parent is P: it keeps that joint's origin
    xyz (a joint frame is tied to its parent link) and limits; a parent/child pair the full hand
    does not have gets GET-Zero's bridge rpy (and, for the thumb, motor 15's name).

    Args:
        hand_id: the hand's id or name.
        chains: finger -> the link kinds it keeps after the palm, proximal first (one of the base's
            chains, e.g. ``["mcp_joint", "pip", "fingertip"]``); a finger not named keeps none.
        extended: suffixed names of the links to extend, without ``_long`` (``{"dip_2", "mcp_joint"}``).
        description: a line for people.

    Returns:
        The checked :class:`Hand` (:func:`hand_from_parts`).

    Raises:
        HandError: an extended link the hand does not keep, links no LEAP part joins, or a failed check.
    """
    base = base_hand()
    joints: list[Joint] = []
    links = [Link(base.base_link, base.base_link)]
    unused = set(extended)
    for finger in base.fingers:
        finger_joints, finger_links = finger_chain(finger, chains.get(finger, []), extended)
        joints += finger_joints
        links += finger_links
        unused -= {link.name.removesuffix(LONG) for link in finger_links}
    if unused:
        names = ", ".join(sorted(stem + LONG for stem in unused))
        raise HandError(f"hand {hand_id!r}: extended link(s) {names} not present in this hand")
    return hand_from_parts(hand_id, joints, links, description)


def finger_chain(finger: str, kinds: list[str], extended: set[str]) -> tuple[list[Joint], list[Link]]:
    """Joints and links of one finger that keeps link ``kinds`` (proximal first) after the palm.

    Args:
        finger: ``index``, ``thumb``, ``middle`` or ``ring``.
        kinds: the link kinds it keeps, proximal first (empty: the finger is absent).
        extended: suffixed names of the links to extend, without ``_long``.

    Returns:
        (joints, links) of the finger, proximal first; the joint after an extended link sits 1.5 cm
        further along that link (origin xyz in m).

    Raises:
        HandError: two consecutive kinds that no LEAP part joins.
    """
    base = base_hand()
    cfg = base.fingers[finger]
    originals = {base.joints[name]["parent"]: name for name in cfg.joints}
    joints, links = [], []
    parent_kind, parent_name, parent_long = base.base_link, base.base_link, False
    for kind in kinds:
        stem = kind + cfg.suffix
        long = stem in extended
        child_name = stem + (LONG if long else "")
        original = base.joints[originals[parent_kind]]
        pair = f"{parent_kind}/{kind}"
        if original["child"] == kind:
            name, rpy = originals[parent_kind], tuple(original["rpy"])
        elif pair in base.bridge_rpy:
            name, rpy = base.bridge_name.get(pair, originals[parent_kind]), base.bridge_rpy[pair]
        else:
            raise HandError(f"{finger} finger: links {parent_kind} -> {kind} cannot be joined "
                            "(no LEAP part connects them)")
        xyz = np.asarray(original["xyz"], dtype=float)
        if parent_long:
            xyz = xyz + base.extension_length * np.asarray(base.kinds[parent_kind].extension_direction)
        joints.append(Joint(name, parent_name, child_name, tuple(float(v) for v in xyz), rpy,
                            base.joint_axis, float(original["lower"]), float(original["upper"])))
        links.append(Link(child_name, kind, long))
        parent_kind, parent_name, parent_long = kind, child_name, long
    return joints, links
