"""The data model of a hand (joints, links) and the checked builder every hand goes through.

The checks themselves are in :mod:`checks`; the base LEAP v1 description a hand refers to (link kinds,
fingers, motor ids) is in :mod:`base`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from lerobot_get.errors import HandError
from lerobot_get.hands.base import Geom, base_hand
from lerobot_get.hands.checks import check_parts


@dataclass(frozen=True)
class Joint:
    """A revolute joint. Its name is the Dynamixel motor id that drives it ("0".."15").

    Args:
        name: the motor id.
        parent_link, child_link: the links it joins.
        origin_xyz: the joint frame's position in the parent link's frame, m.
        origin_rpy: the joint frame's roll, pitch, yaw in the parent link's frame, rad (URDF convention).
        axis: unit rotation axis in the joint frame.
        lower, upper: joint limits, rad, inside (-pi, pi).
    """

    name: str
    parent_link: str
    child_link: str
    origin_xyz: tuple[float, float, float]
    origin_rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float

    def to_dict(self) -> dict:
        """The joint as JSON-able data (``Hand.from_dict`` reads it back).

        Returns:
            ``name``, ``parent_link``, ``child_link``, ``origin_xyz`` (m), ``origin_rpy`` (rad), ``axis``,
            ``lower`` and ``upper`` (rad); tuples as lists.
        """
        return {
            "name": self.name,
            "parent_link": self.parent_link,
            "child_link": self.child_link,
            "origin_xyz": list(self.origin_xyz),
            "origin_rpy": list(self.origin_rpy),
            "axis": list(self.axis),
            "lower": self.lower,
            "upper": self.upper,
        }


@dataclass(frozen=True)
class Link:
    """A rigid link; ``kind`` picks its geometry and inertia from the base description.

    Args:
        name: the link's name (``dip_2``, ``fingertip_long``).
        kind: its :class:`~lerobot_get.hands.base.LinkKind` name (``dip``, ``fingertip``).
        extended: printed 1.5 cm longer (its name ends in ``_long``).
    """

    name: str
    kind: str
    extended: bool = False


@dataclass(frozen=True)
class Hand:
    """One hand variant: joints ordered by motor id, the links they connect, the original DFS order.

    Built and checked by :func:`hand_from_parts` (or :meth:`from_dict`); per-joint arrays it gives
    (``lower``, ``upper``, ``grasp_pose``, ``flexion_mask``) are (dof,) in ``joints`` order.

    Args:
        id: a zero-padded GET-Zero id (``"139"``) or a user hand's name.
        joints: the joints, sorted by motor id.
        links: the links, the base link first.
        dfs_order: joint names in GET-Zero's depth-first order (finger by finger: index, thumb, middle,
            ring, each from the palm out); the ET+DFS baseline's token order.
        base_link: the palm link.
        description: a line for people (which fingers, which links extended).
    """

    id: str
    joints: tuple[Joint, ...]
    links: tuple[Link, ...]
    dfs_order: tuple[str, ...]
    base_link: str = "palm_lower"
    description: str = ""
    _index: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        self._index.update({j.name: i for i, j in enumerate(self.joints)})

    @property
    def joint_names(self) -> list[str]:
        """The motor ids of the joints, in ``joints`` order (sorted by motor id)."""
        return [j.name for j in self.joints]

    @property
    def dof(self) -> int:
        """How many joints (motors) the hand has, 1-16."""
        return len(self.joints)

    def joint(self, name: str) -> Joint:
        """The joint driven by motor ``name``.

        Args:
            name: a motor id the hand has.

        Returns:
            The :class:`Joint`.

        Raises:
            KeyError: the hand has no such joint.
        """
        return self.joints[self._index[name]]

    def index(self, name: str) -> int:
        """Where joint ``name`` sits in ``joints`` (the column of per-joint arrays).

        Args:
            name: a motor id the hand has.

        Returns:
            Its index, 0 to dof - 1.

        Raises:
            KeyError: the hand has no such joint.
        """
        return self._index[name]

    def link(self, name: str) -> Link:
        """The link called ``name``.

        Args:
            name: a link name of this hand.

        Returns:
            The :class:`Link`.

        Raises:
            KeyError: the hand has no such link.
        """
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(name)

    def parent_joint(self, name: str) -> str | None:
        """The joint one step nearer the palm along joint ``name``'s finger.

        Args:
            name: a motor id the hand has.

        Returns:
            The motor id of the joint whose child link carries joint ``name``, or None for a joint on the palm.
        """
        parent_link = self.joint(name).parent_link
        for j in self.joints:
            if j.child_link == parent_link:
                return j.name
        return None

    @property
    def extended_links(self) -> list[str]:
        """The names of the links printed 1.5 cm longer, sorted (``["dip_long", "fingertip_2_long"]``)."""
        return sorted(link.name for link in self.links if link.extended)

    @property
    def fingers(self) -> dict[str, int]:
        """Joint count per finger: ``{"index": 0-4, "thumb": 3-4, "middle": 0-4, "ring": 0-4}`` for the family."""
        base = base_hand()
        return {f: sum(n in self._index for n in cfg.joints) for f, cfg in base.fingers.items()}

    @property
    def lower(self) -> np.ndarray:
        """(dof,) lower joint limits, rad, in ``joints`` order."""
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        """(dof,) upper joint limits, rad, in ``joints`` order."""
        return np.array([j.upper for j in self.joints])

    @property
    def grasp_pose(self) -> np.ndarray:
        """The canonical in-palm cube grasp for the joints present, clipped to their limits.

        A 3-joint thumb (motor 14 removed, motor 15 at its place) has its own thumb pose, as in GET-Zero.

        Returns:
            (dof,) joint angles, rad, in ``joints`` order.
        """
        base = base_hand()
        pose = base.grasp_pose | (base.short_thumb_grasp_pose if self.has_short_thumb else {})
        return np.clip([pose[j.name] for j in self.joints], self.lower, self.upper)

    @property
    def has_short_thumb(self) -> bool:
        """True for the 3-joint thumb: thumb_dip removed, motor 15 drives the tip from thumb_pip."""
        return "15" in self._index and "14" not in self._index

    @property
    def flexion_mask(self) -> np.ndarray:
        """(dof,) float: 1 for joints that curl a finger towards the palm, 0 for side (abduction) joints."""
        side = base_hand().side_joints
        return np.array([0.0 if j.name in side else 1.0 for j in self.joints])

    def to_dict(self) -> dict:
        """A plain, JSON-able description from which :meth:`from_dict` rebuilds the same hand.

        Returns:
            ``id``, ``description``, ``base_link``, ``joints`` (each :meth:`Joint.to_dict`), ``links``
            (``name``, ``kind``, ``extended``) and ``dfs_order``.
        """
        return {
            "id": self.id,
            "description": self.description,
            "base_link": self.base_link,
            "joints": [j.to_dict() for j in self.joints],
            "links": [{"name": link.name, "kind": link.kind, "extended": link.extended} for link in self.links],
            "dfs_order": list(self.dfs_order),
        }

    @classmethod
    def from_dict(cls, data: dict, hand_id: str | None = None) -> Hand:
        """Rebuild a hand from :meth:`to_dict`'s data (a dataset's ``meta/embodiments.json``, a user hand's
        ``hand.json``), checked as every hand is (:func:`hand_from_parts`).

        Args:
            data: the description; a joint without ``axis`` takes the base hand's.
            hand_id: the id to give it (default: ``data["id"]``).

        Returns:
            The :class:`Hand`.

        Raises:
            HandError: a field is missing or malformed, or the parts do not make a LEAP-derived hand.
        """
        try:
            joints = [
                Joint(
                    name=str(j["name"]),
                    parent_link=str(j["parent_link"]),
                    child_link=str(j["child_link"]),
                    origin_xyz=_vec(j["origin_xyz"], 3, f"joint {j['name']} origin_xyz"),
                    origin_rpy=_vec(j["origin_rpy"], 3, f"joint {j['name']} origin_rpy"),
                    axis=_vec(j.get("axis", base_hand().joint_axis), 3, f"joint {j['name']} axis"),
                    lower=float(j["lower"]),
                    upper=float(j["upper"]),
                )
                for j in data["joints"]
            ]
            links = [Link(str(k["name"]), str(k["kind"]), bool(k.get("extended", False))) for k in data["links"]]
        except (KeyError, TypeError) as e:
            raise HandError(f"hand description is missing or has a malformed field: {e}") from None
        return hand_from_parts(hand_id or str(data["id"]), joints, links, description=data.get("description", ""))


def _vec(value, n: int, what: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise HandError(f"{what} must be {n} numbers, got {value!r}") from None
    if len(out) != n or not all(np.isfinite(out)):
        raise HandError(f"{what} must be {n} finite numbers, got {value!r}")
    return out


def hand_from_parts(hand_id: str, joints: list[Joint], links: list[Link], description: str = "") -> Hand:
    """Check a set of joints and links is a LEAP-derived hand (a tree on the palm, motor-id joints) and build it.

    The checks: unique joint and link names; links named as LEAP v1's (kind and ``_long`` agreeing with
    ``kind`` and ``extended``, only extendable kinds extended); joints named by motor id, each moving a
    link of its own finger; finite limits strictly inside (-pi, pi) with lower < upper; finite origins
    at most ``checks.MAX_JOINT_OFFSET_M`` from the parent frame; non-zero axes; one tree from the palm reaching
    every link, each finger a chain.

    Args:
        hand_id: the hand's id or name.
        joints: its joints, any order.
        links: its links, the base link among them.
        description: a line for people.

    Returns:
        The :class:`Hand`: joints sorted by motor id with unit axes, links with the base first, and the
        DFS order (finger by finger: index, thumb, middle, ring, each from the palm out).

    Raises:
        HandError: the first check that fails, in one line naming the joint or link.
    """
    base = base_hand()
    dfs = check_parts(hand_id, joints, links)
    axis_normalised = [
        Joint(j.name, j.parent_link, j.child_link, j.origin_xyz, j.origin_rpy,
              tuple(float(a) for a in np.asarray(j.axis) / np.linalg.norm(j.axis)), j.lower, j.upper)
        for j in sorted(joints, key=lambda j: int(j.name))
    ]
    ordered_links = sorted(links, key=lambda link: (link.name != base.base_link, link.name))
    return Hand(hand_id, tuple(axis_normalised), tuple(ordered_links), tuple(dfs), base.base_link, description)


def link_geoms(link: Link) -> list[Geom]:
    """The link's primitives in its own frame, distal ones moved out and a spacer added if extended.

    Args:
        link: a link of some hand.

    Returns:
        Its kind's :class:`~lerobot_get.hands.base.Geom` list; if extended, the distal ones moved 1.5 cm
        along the kind's extension direction, plus the kind's spacer (where it has one).
    """
    kind = base_hand().kinds[link.kind]
    if not link.extended:
        return list(kind.geoms)
    offset = base_hand().extension_length * np.asarray(kind.extension_direction)
    geoms = [g.shifted(offset) if g.distal else g for g in kind.geoms]
    return geoms + ([kind.spacer] if kind.spacer is not None else [])


NAME_RE = re.compile(r"^[a-z][a-z0-9_-]{0,39}$")
