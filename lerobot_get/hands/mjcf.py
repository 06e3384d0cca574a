"""MJCF of a hand alone, built with MuJoCo's MjSpec: palm fixed and facing up, position actuators.

Actuation follows GET-Zero's PD (kp 3 N m/rad, kd 0.1 N m s/rad, |torque| <= 0.5 N m, joint friction
0.01, armature 0.001): a MuJoCo ``position`` actuator with ``kv`` is exactly that PD, with
ctrl = joint target in radians. Armature is also what keeps the light distal links stable at a 10 ms step.
"""

from __future__ import annotations

import mujoco
import numpy as np

from lerobot_get.hands.base import base_hand
from lerobot_get.hands.spec import Hand, link_geoms
from lerobot_get.hands.urdf import link_rgba

PALM_HEIGHT = 0.5  # m; the world is empty, the height only keeps the floor of a scene out of the way
PALM_UP_QUAT = (0.0, 1.0, 0.0, 0.0)  # pi about x: the palm faces +z (GET-Zero and Menagerie)
KP, KV, TORQUE_LIMIT = 3.0, 0.1, 0.5
JOINT_FRICTION, ARMATURE = 0.01, 0.001
TIMESTEP = 0.01
HAND_FRICTION = 1.0


def build_spec(hand: Hand) -> mujoco.MjSpec:
    """The hand as an editable MuJoCo model (the simulator and the renderer add their scene to it).

    Palm fixed at z ``PALM_HEIGHT`` (0.5 m) facing up; one hinge per joint named by motor id (limits in
    rad, armature ``ARMATURE``, friction loss ``JOINT_FRICTION``); one ``position`` actuator per joint,
    also named by motor id (kp ``KP`` N m/rad, kv ``KV`` N m s/rad, |torque| <= ``TORQUE_LIMIT`` N m,
    ctrl = joint target in rad); a 10 ms implicit-fast step; only fingertips touch the palm.

    Args:
        hand: the hand.

    Returns:
        A fresh ``mujoco.MjSpec`` (compile with ``.compile()``).
    """
    spec = mujoco.MjSpec()
    spec.modelname = f"leap_hand_{hand.id}"
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL

    bodies = {}
    palm = spec.worldbody.add_body(name=hand.base_link, pos=[0, 0, PALM_HEIGHT], quat=list(PALM_UP_QUAT))
    bodies[hand.base_link] = palm
    _add_link(palm, hand.link(hand.base_link))
    for name in hand.dfs_order:
        joint = hand.joint(name)
        parent = bodies[joint.parent_link]
        w, x, y, z = _rpy_quat(joint.origin_rpy)
        body = parent.add_body(name=joint.child_link, pos=list(joint.origin_xyz), quat=[w, x, y, z])
        body.add_joint(
            name=name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=list(joint.axis),
            range=[joint.lower, joint.upper],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            armature=ARMATURE,
            frictionloss=JOINT_FRICTION,
        )
        _add_link(body, hand.link(joint.child_link))
        bodies[joint.child_link] = body

    for name in hand.joint_names:
        joint = hand.joint(name)
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=KP, kv=KV)
        act.ctrlrange = [joint.lower, joint.upper]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-TORQUE_LIMIT, TORQUE_LIMIT]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE

    # The printed parts around each knuckle overlap their neighbours by design: like Menagerie,
    # let only fingertip links touch the palm, and keep palm-mounted links apart. (MuJoCo's
    # parent filter does not cover the palm: it is welded to the world.)
    palm_mounted = [j.child_link for j in hand.joints if j.parent_link == hand.base_link]
    for link in hand.links:
        is_tip = link.kind in ("fingertip", "thumb_fingertip")
        if link.name != hand.base_link and (not is_tip or link.name in palm_mounted):
            spec.add_exclude(bodyname1=hand.base_link, bodyname2=link.name)
    for i, a in enumerate(palm_mounted):
        for b in palm_mounted[i + 1 :]:
            spec.add_exclude(bodyname1=a, bodyname2=b)
    return spec


def _add_link(body, link) -> None:
    """The link's inertia (explicit, from the base description) and its primitives."""
    kind = base_hand().kinds[link.kind]
    body.mass, body.ipos = kind.mass, list(kind.com)
    body.iquat, body.inertia = list(kind.inertia_quat), list(kind.inertia_diag)
    body.explicitinertial = True
    for i, geom in enumerate(link_geoms(link)):
        kwargs = dict(name=f"{link.name}_{i}", rgba=list(link_rgba(link, geom)),
                      friction=[HAND_FRICTION, 0.005, 0.0001])
        if geom.type == "box":
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(geom.size), pos=list(geom.pos),
                          quat=list(geom.quat), **kwargs)
        else:
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[geom.size[0], 0, 0],
                          fromto=list(geom.fromto), **kwargs)


def _rpy_quat(rpy) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_euler2Quat(quat, np.asarray(rpy, dtype=float), "XYZ")
    return quat


def mjcf_text(hand: Hand) -> str:
    """The hand's MJCF file, as ``hand export --format mjcf`` writes it.

    Args:
        hand: the hand.

    Returns:
        :func:`build_spec`'s model as MJCF XML text.
    """
    return build_spec(hand).to_xml()


def compile_model(hand: Hand) -> mujoco.MjModel:
    """The hand's compiled MuJoCo model (no cube: the task adds it).

    Args:
        hand: the hand.

    Returns:
        :func:`build_spec`'s model, compiled.
    """
    return build_spec(hand).compile()
