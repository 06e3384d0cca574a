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
    type: str  # box | capsule
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    fromto: tuple[float, ...] | None = None
    distal: bool = False
    tip: bool = False

    def shifted(self, offset: np.ndarray) -> Geom:
        fromto = None if self.fromto is None else tuple(np.asarray(self.fromto) + np.tile(offset, 2))
        pos = tuple(np.asarray(self.pos) + offset)
        return Geom(self.type, self.size, pos, self.quat, fromto, self.distal, self.tip)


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
    short_thumb_grasp_pose: dict[str, float]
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
