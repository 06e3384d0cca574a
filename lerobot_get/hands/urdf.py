"""URDF of a hand variant (primitive geometry, no meshes), written and read with yourdfpy."""

from __future__ import annotations

import io

import numpy as np
import yourdfpy
from scipy.spatial.transform import Rotation

from lerobot_get.errors import HandError
from lerobot_get.hands.base import Geom, base_hand
from lerobot_get.hands.kinematics import rpy_matrix
from lerobot_get.hands.spec import Hand, Joint, Link, link_geoms


def _pose(pos, rot: np.ndarray | None = None) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = pos
    if rot is not None:
        t[:3, :3] = rot
    return t


def _quat_matrix(wxyz) -> np.ndarray:
    w, x, y, z = wxyz
    return Rotation.from_quat([x, y, z, w]).as_matrix()


def _geometries(geom: Geom) -> list[tuple[np.ndarray, yourdfpy.Geometry]]:
    """URDF has no capsule: a capsule becomes a cylinder and two end spheres."""
    if geom.type == "box":
        box = yourdfpy.Geometry(box=yourdfpy.Box(size=2 * np.asarray(geom.size)))
        return [(_pose(geom.pos, _quat_matrix(geom.quat)), box)]
    a, b = np.asarray(geom.fromto[:3]), np.asarray(geom.fromto[3:])
    radius = geom.size[0]
    axis = (b - a) / np.linalg.norm(b - a)
    rot, _ = Rotation.align_vectors([axis], [[0.0, 0.0, 1.0]])
    sphere = yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=radius))
    return [
        (_pose((a + b) / 2, rot.as_matrix()),
         yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=float(np.linalg.norm(b - a))))),
        (_pose(a), sphere),
        (_pose(b), sphere),
    ]


def link_rgba(link: Link, geom: Geom) -> tuple[float, ...]:
    """The colour one primitive of a link is drawn in (URDF material, MJCF geom).

    Args:
        link: the link.
        geom: one of its primitives (:func:`~lerobot_get.hands.spec.link_geoms`).

    Returns:
        (r, g, b, a) in [0, 1]: the soft-tip colour for tip primitives, else the extended-link colour
        for an extended link, else its kind's colour.
    """
    base = base_hand()
    if geom.tip:
        return base.tip_rgba
    return base.extended_rgba if link.extended else base.kinds[link.kind].rgba


def _link(link: Link) -> yourdfpy.Link:
    kind = base_hand().kinds[link.kind]
    visuals, collisions = [], []
    for g_index, geom in enumerate(link_geoms(link)):
        material = yourdfpy.Material(name=None, color=yourdfpy.Color(rgba=np.asarray(link_rgba(link, geom))))
        for p_index, (origin, geometry) in enumerate(_geometries(geom)):
            name = f"{link.name}_{g_index}_{p_index}"
            visuals.append(yourdfpy.Visual(name=name, origin=origin, geometry=geometry, material=material))
            collisions.append(yourdfpy.Collision(name=name, origin=origin, geometry=geometry))
    principal = _quat_matrix(kind.inertia_quat)
    inertia = principal @ np.diag(kind.inertia_diag) @ principal.T
    inertial = yourdfpy.Inertial(origin=_pose(kind.com), mass=kind.mass, inertia=inertia)
    return yourdfpy.Link(name=link.name, inertial=inertial, visuals=visuals, collisions=collisions)


def _joint(joint: Joint) -> yourdfpy.Joint:
    base = base_hand()
    return yourdfpy.Joint(
        name=joint.name,
        type="revolute",
        parent=joint.parent_link,
        child=joint.child_link,
        origin=_pose(joint.origin_xyz, rpy_matrix(joint.origin_rpy)),
        axis=np.asarray(joint.axis),
        limit=yourdfpy.Limit(effort=base.joint_effort, velocity=base.joint_velocity,
                             lower=joint.lower, upper=joint.upper),
    )


def to_urdf(hand: Hand) -> yourdfpy.URDF:
    """The hand as a yourdfpy model, for writing (no scene graph: that is what made writing slow).

    Args:
        hand: the hand.

    Returns:
        A ``yourdfpy.URDF``: links with primitive visuals and collisions (a capsule as a cylinder and
        two spheres) and explicit inertials, revolute joints named by motor id in DFS order.
    """
    robot = yourdfpy.Robot(
        name=f"leap_hand_{hand.id}",
        links=[_link(link) for link in hand.links],
        joints=[_joint(hand.joint(name)) for name in hand.dfs_order],
    )
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def urdf_text(hand: Hand) -> str:
    """The hand's URDF file, as ``hand export --format urdf`` writes it.

    Args:
        hand: the hand.

    Returns:
        :func:`to_urdf`'s model as URDF XML text (primitive geometry only, joints named by motor id).
    """
    text = to_urdf(hand).write_xml_string()
    return text.decode() if isinstance(text, bytes) else text


def load_urdf(text: str, source: str = "URDF") -> yourdfpy.URDF:
    """Parse URDF text without meshes or a scene graph (a broken tree must not raise deep inside yourdfpy).

    Args:
        text: the URDF XML.
        source: what to name in error messages (a file name).

    Returns:
        The yourdfpy model.

    Raises:
        HandError: the text is not a URDF yourdfpy can read.
    """
    try:
        return yourdfpy.URDF.load(io.BytesIO(text.encode()), build_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False)
    except Exception as e:  # yourdfpy raises lxml, ValueError or its own URDFError types
        detail = str(e).splitlines()[0] if str(e) else "parse error"
        raise HandError(f"{source}: not a readable URDF ({type(e).__name__}: {detail})") from None
