"""The base LEAP v1 description (hand_configs/leap_v1.yaml) every hand variant is built from."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import yaml

from lerobot_get.errors import HandError
from lerobot_get.paths import HAND_CONFIGS

MOTOR_IDS = tuple(str(i) for i in range(16))
LONG = "_long"

@dataclass(frozen=True)
class Geom:
    """One collision and visual primitive of a link kind, in the link's frame (MuJoCo's conventions).

    Args:
        type: ``"box"`` or ``"capsule"``.
        size: a box's half-sizes (3, m); a capsule's radius first (m).
        pos: a box's centre, m.
        quat: a box's orientation, (w, x, y, z).
        fromto: a capsule's two end points (6, m: x1 y1 z1 x2 y2 z2); None for a box.
        distal: beyond the joint a 1.5 cm extension moves, so an extended link shifts it outwards.
        tip: part of the soft fingertip (coloured as the tips are).
    """

    type: str  # box | capsule
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    fromto: tuple[float, ...] | None = None
    distal: bool = False
    tip: bool = False

    def shifted(self, offset: np.ndarray) -> Geom:
        """The same primitive moved by ``offset``.

        Args:
            offset: (3,) translation in the link's frame, m.

        Returns:
            A new :class:`Geom` with ``pos`` (and both ``fromto`` ends) moved.
        """
        fromto = None if self.fromto is None else tuple(np.asarray(self.fromto) + np.tile(offset, 2))
        pos = tuple(np.asarray(self.pos) + offset)
        return Geom(self.type, self.size, pos, self.quat, fromto, self.distal, self.tip)


@dataclass(frozen=True)
class LinkKind:
    """A link of LEAP v1 (``mcp_joint``, ``pip``, ``dip``, ``fingertip``, the thumb's and the palm's):
    what every link of that kind in any variant is made of.

    Args:
        name: the kind, the link name without finger suffix (``dip`` for ``dip_2``).
        mass: kg.
        com: centre of mass in the link frame, m.
        inertia_quat: orientation (w, x, y, z) of the principal axes of inertia.
        inertia_diag: principal moments of inertia, kg m^2.
        rgba: colour, each channel in [0, 1].
        geoms: the link's primitives (:class:`Geom`).
        extension_direction: unit vector in the link frame along which an extension lengthens the link
            (None: the kind cannot be extended).
        spacer: the primitive an extended link adds to bridge its 1.5 cm gap (None: none needed).
    """

    name: str
    mass: float
    com: tuple[float, float, float]
    inertia_quat: tuple[float, float, float, float]
    inertia_diag: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    geoms: tuple[Geom, ...]
    extension_direction: tuple[float, float, float] | None = None
    spacer: Geom | None = None


@dataclass(frozen=True)
class FingerConfig:
    """One finger of LEAP v1.

    Args:
        name: ``index``, ``thumb``, ``middle`` or ``ring``.
        chain: which link sequences it can keep (a key of :attr:`BaseHand.chains`: ``main`` or ``thumb``).
        suffix: what its link names end with (``""``, ``_2``, ``_3``).
        joints: its motor ids in chain order from the palm (index: ``1 0 2 3``).
    """

    name: str
    chain: str
    suffix: str
    joints: tuple[str, ...]


@dataclass(frozen=True)
class BaseHand:
    """The parsed base description (hand_configs/leap_v1.yaml); every variant is assembled from it.

    Args:
        base_link: the palm link's name (``palm_lower``).
        joint_axis: every joint's rotation axis in its child link's frame.
        joint_effort: the URDF's joint effort limit, N m.
        joint_velocity: the URDF's joint velocity limit, rad/s.
        kinds: link kind name -> :class:`LinkKind`.
        fingers: finger name -> :class:`FingerConfig`, in GET's finger order (index, thumb, middle, ring).
        joints: motor id -> the full hand's joint (``parent``, ``child`` link kinds, ``xyz`` in m, ``rpy``
            in rad, ``lower`` and ``upper`` limits in rad).
        chains: chain name -> the link-kind sequences a finger of that chain may keep, full first.
        bridge_rpy: ``"parent/child"`` link-kind pair that the full hand never joins -> the joint's
            origin rpy there, rad (GET-Zero's).
        bridge_name: such a pair -> the name (motor id) of the joint bridging it, where not the usual one.
        extension_length: how far an extended link moves the next joint, m (0.015).
        extendable: the link kinds that can be extended.
        extended_rgba: the colour of extended links.
        tip_rgba: the colour of the soft fingertips.
        grasp_pose: motor id -> the in-palm cube grasp angle, rad.
        short_thumb_grasp_pose: motor id -> the thumb's grasp angle for the 3-joint thumb, rad.
        side_joints: the motor ids of the side (abduction) joints.
    """

    base_link: str
    joint_axis: tuple[float, float, float]
    joint_effort: float
    joint_velocity: float
    kinds: dict[str, LinkKind]
    fingers: dict[str, FingerConfig]
    joints: dict[str, dict]
    chains: dict[str, list[list[str]]]
    bridge_rpy: dict[str, tuple[float, float, float]]
    bridge_name: dict[str, str]
    extension_length: float
    extendable: tuple[str, ...]
    extended_rgba: tuple[float, ...]
    tip_rgba: tuple[float, ...]
    grasp_pose: dict[str, float]
    short_thumb_grasp_pose: dict[str, float]
    side_joints: tuple[str, ...]

    def finger_of_joint(self, name: str) -> str:
        """Which finger a motor belongs to.

        Args:
            name: a motor id, ``"0"``..``"15"``.

        Returns:
            ``index``, ``thumb``, ``middle`` or ``ring``.

        Raises:
            KeyError: not a LEAP motor id.
        """
        for f, cfg in self.fingers.items():
            if name in cfg.joints:
                return f
        raise KeyError(name)

    def kind_of_link(self, link_name: str) -> tuple[str, str | None, bool]:
        """Split a link name into what it is: ``dip_2_long`` -> ``("dip", "middle", True)``.

        Args:
            link_name: a LEAP v1 link name, optionally ending in ``_long``.

        Returns:
            (kind, finger, extended): the link kind, its finger (None for the palm), and whether the name
            marks it extended.

        Raises:
            HandError: not a LEAP v1 link name.
        """
        extended = link_name.endswith(LONG)
        stem = link_name[: -len(LONG)] if extended else link_name
        if stem == self.base_link:
            return stem, None, extended
        for f, cfg in self.fingers.items():
            for kind in self.chains[cfg.chain][0]:
                if stem == kind + cfg.suffix:
                    return kind, f, extended
        raise HandError(f"unknown link {link_name!r}: not a LEAP v1 link "
                        "(e.g. mcp_joint, dip_2, thumb_fingertip, optionally with '_long')")


def _geom(d: dict) -> Geom:
    return Geom(
        type=d["type"],
        size=tuple(d["size"]),
        pos=tuple(d.get("pos", (0.0, 0.0, 0.0))),
        quat=tuple(d.get("quat", (1.0, 0.0, 0.0, 0.0))),
        fromto=tuple(d["fromto"]) if "fromto" in d else None,
        distal=bool(d.get("distal", False)),
        tip=bool(d.get("tip", False)),
    )


@functools.cache
def base_hand() -> BaseHand:
    """The base description, read once per process from the package's hand_configs/leap_v1.yaml.

    Returns:
        The :class:`BaseHand` every variant is built from.
    """
    raw = yaml.safe_load((HAND_CONFIGS / "leap_v1.yaml").read_text())
    kinds = {
        name: LinkKind(
            name=name,
            mass=k["mass"],
            com=tuple(k["com"]),
            inertia_quat=tuple(k["inertia_quat"]),
            inertia_diag=tuple(k["inertia_diag"]),
            rgba=tuple(k["rgba"]),
            geoms=tuple(_geom(g) for g in k["geoms"]),
            extension_direction=tuple(k["extension_direction"]) if "extension_direction" in k else None,
            spacer=_geom(k["spacer"]) if "spacer" in k else None,
        )
        for name, k in raw["link_kinds"].items()
    }
    fingers = {f: FingerConfig(f, c["chain"], c["suffix"], tuple(c["joints"])) for f, c in raw["fingers"].items()}
    return BaseHand(
        base_link=raw["base_link"],
        joint_axis=tuple(raw["joint_axis"]),
        joint_effort=raw["joint_effort"],
        joint_velocity=raw["joint_velocity"],
        kinds=kinds,
        fingers=fingers,
        joints={str(k): v for k, v in raw["joints"].items()},
        chains=raw["chains"],
        bridge_rpy={k: tuple(v) for k, v in raw["bridge_rpy"].items()},
        bridge_name={k: str(v) for k, v in raw["bridge_name"].items()},
        extension_length=raw["extension_length"],
        extendable=tuple(raw["extendable"]),
        extended_rgba=tuple(raw["extended_rgba"]),
        tip_rgba=tuple(raw["tip_rgba"]),
        grasp_pose={str(k): float(v) for k, v in raw["grasp_pose"].items()},
        short_thumb_grasp_pose={str(k): float(v) for k, v in raw["short_thumb_grasp_pose"].items()},
        side_joints=tuple(str(j) for j in raw["side_joints"]),
    )
