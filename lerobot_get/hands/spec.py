"""The data model of a hand (joints, links, geometry) and the base LEAP v1 description it is built from."""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field

import numpy as np
import yaml

from lerobot_get.hands.errors import HandError
from lerobot_get.paths import HAND_CONFIGS

MOTOR_IDS = tuple(str(i) for i in range(16))
LONG = "_long"


@dataclass(frozen=True)
class Joint:
    """A revolute joint. Its name is the Dynamixel motor id that drives it ("0".."15")."""

    name: str
    parent_link: str
    child_link: str
    origin_xyz: tuple[float, float, float]
    origin_rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float

    def to_dict(self) -> dict:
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
    """A rigid link; ``kind`` picks its geometry and inertia from the base description."""

    name: str
    kind: str
    extended: bool = False


@dataclass(frozen=True)
class Hand:
    """One hand variant: joints ordered by motor id, the links they connect, the original DFS order."""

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
        return [j.name for j in self.joints]

    @property
    def dof(self) -> int:
        return len(self.joints)

    def joint(self, name: str) -> Joint:
        return self.joints[self._index[name]]

    def index(self, name: str) -> int:
        return self._index[name]

    def link(self, name: str) -> Link:
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(name)

    def parent_joint(self, name: str) -> str | None:
        """The joint whose child link carries joint ``name`` (None for joints on the palm)."""
        parent_link = self.joint(name).parent_link
        for j in self.joints:
            if j.child_link == parent_link:
                return j.name
        return None

    @property
    def extended_links(self) -> list[str]:
        return sorted(link.name for link in self.links if link.extended)

    @property
    def fingers(self) -> dict[str, int]:
        """Joint count per finger (index, thumb, middle, ring)."""
        base = base_hand()
        return {f: sum(n in self._index for n in cfg.joints) for f, cfg in base.fingers.items()}

    @property
    def lower(self) -> np.ndarray:
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        return np.array([j.upper for j in self.joints])

    @property
    def grasp_pose(self) -> np.ndarray:
        """The canonical in-palm cube grasp for the joints present, clipped to their limits."""
        pose = base_hand().grasp_pose
        return np.clip([pose[j.name] for j in self.joints], self.lower, self.upper)

    @property
    def flexion_mask(self) -> np.ndarray:
        """1 for joints that curl a finger towards the palm, 0 for side (abduction) joints."""
        side = base_hand().side_joints
        return np.array([0.0 if j.name in side else 1.0 for j in self.joints])

    def to_dict(self) -> dict:
        """A plain, JSON-able description from which :meth:`from_dict` rebuilds the same hand."""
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
        from lerobot_get.hands.validate import hand_from_parts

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


# ---------------------------------------------------------------------------------------------
# The base description (hand_configs/leap_v1.yaml)


@dataclass(frozen=True)
class Geom:
    type: str  # box | capsule
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    fromto: tuple[float, ...] | None = None
    distal: bool = False
    tip: bool = False

    def shifted(self, offset: np.ndarray) -> Geom:
        fromto = None if self.fromto is None else tuple(np.asarray(self.fromto) + np.tile(offset, 2))
        return Geom(self.type, self.size, tuple(np.asarray(self.pos) + offset), self.quat, fromto, self.distal, self.tip)


@dataclass(frozen=True)
class LinkKind:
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
    name: str
    chain: str
    suffix: str
    joints: tuple[str, ...]


@dataclass(frozen=True)
class BaseHand:
    """The parsed base description; every variant is assembled from it."""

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
    side_joints: tuple[str, ...]

    def finger_of_joint(self, name: str) -> str:
        for f, cfg in self.fingers.items():
            if name in cfg.joints:
                return f
        raise KeyError(name)

    def kind_of_link(self, link_name: str) -> tuple[str, str | None, bool]:
        """Split a link name into (kind, finger, extended): ``dip_2_long`` -> (dip, middle, True)."""
        extended = link_name.endswith(LONG)
        stem = link_name[: -len(LONG)] if extended else link_name
        if stem == self.base_link:
            return stem, None, extended
        for f, cfg in self.fingers.items():
            for kind in self.chains[cfg.chain][0]:
                if stem == kind + cfg.suffix:
                    return kind, f, extended
        raise HandError(f"unknown link {link_name!r}: not a LEAP v1 link (e.g. mcp_joint, dip_2, thumb_fingertip, optionally with '_long')")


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
        side_joints=tuple(str(j) for j in raw["side_joints"]),
    )


def link_geoms(link: Link) -> list[Geom]:
    """The link's primitives in its own frame, distal ones moved out and a spacer added if extended."""
    kind = base_hand().kinds[link.kind]
    if not link.extended:
        return list(kind.geoms)
    offset = base_hand().extension_length * np.asarray(kind.extension_direction)
    geoms = [g.shifted(offset) if g.distal else g for g in kind.geoms]
    return geoms + ([kind.spacer] if kind.spacer is not None else [])


NAME_RE = re.compile(r"^[a-z][a-z0-9_-]{0,39}$")
