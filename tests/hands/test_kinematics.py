"""Our batched FK against two independent implementations: yourdfpy on our URDF and MuJoCo on our MJCF."""

import mujoco
import numpy as np
import pytest
import yourdfpy

from lerobot_get.hands import HandError, get_hand
from lerobot_get.hands.kinematics import joint_positions
from lerobot_get.hands.mjcf import compile_model
from lerobot_get.hands.urdf import load_urdf, urdf_text

SAMPLE = ["001", "003", "095", "139", "142", "204", "300", "584", "605", "633"]


@pytest.mark.parametrize("hand_id", SAMPLE)
def test_fk_matches_yourdfpy_and_mujoco(hand_id):
    hand = get_hand(hand_id)
    rng = np.random.default_rng(int(hand_id))
    qs = rng.uniform(hand.lower, hand.upper, size=(3, hand.dof))
    ours = joint_positions(hand, qs)  # batched
    urdf = yourdfpy.URDF(robot=load_urdf(urdf_text(hand)).robot, build_scene_graph=True, load_meshes=False)
    model = compile_model(hand)
    data = mujoco.MjData(model)
    palm = model.body(hand.base_link).id
    for q, expected in zip(qs, ours):
        urdf.update_cfg(dict(zip(hand.joint_names, q)))
        via_urdf = np.array([urdf.get_transform(j.child_link, hand.base_link)[:3, 3] for j in hand.joints])
        for name, angle in zip(hand.joint_names, q):
            data.qpos[model.joint(name).qposadr[0]] = angle
        mujoco.mj_kinematics(model, data)
        rot = data.xmat[palm].reshape(3, 3)
        via_mujoco = np.array([rot.T @ (data.xpos[model.body(j.child_link).id] - data.xpos[palm]) for j in hand.joints])
        np.testing.assert_allclose(expected, via_urdf, atol=1e-7)  # 0.1 um
        np.testing.assert_allclose(expected, via_mujoco, atol=1e-7)


def test_fk_at_zero_of_a_palm_joint_is_its_origin():
    hand = get_hand("001")
    p = joint_positions(hand, np.zeros(hand.dof))
    np.testing.assert_allclose(p[hand.index("12")], hand.joint("12").origin_xyz)


def test_fk_rejects_wrong_width():
    with pytest.raises(ValueError, match="16 joints"):
        joint_positions(get_hand("001"), np.zeros(15))


def test_fk_refuses_angles_outside_the_joint_limits():
    hand = get_hand("139")
    q = np.tile(hand.upper, (2, 3, 1))
    joint_positions(hand, q)  # the limits themselves are in
    q[1, 2, hand.index("13")] = -1.0
    with pytest.raises(HandError, match=r"^hand 139: joint 13 angle -1 rad is outside its limits \[-0\.470, 2\.443\]$"):
        joint_positions(hand, q)
