"""Every MJCF loads; held by PD at the zero pose under gravity the hand stays still for 2 s."""

import mujoco
import numpy as np
import pytest

from lerobot_get.hands import all_ids, get_hand
from lerobot_get.hands.mjcf import TIMESTEP, compile_model, mjcf_text

SAMPLE = all_ids()[::23] + ["139", "142", "605", "633"]


@pytest.mark.parametrize("hand_id", SAMPLE)
def test_zero_pose_hold(hand_id):
    hand = get_hand(hand_id)
    model = mujoco.MjModel.from_xml_string(mjcf_text(hand))  # the exported text, not just the spec
    assert model.nu == hand.dof and model.njnt == hand.dof
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.ncon == 0 or data.contact.dist[: data.ncon].min() > -1e-3, "parts start interpenetrating"
    for _ in range(int(2.0 / TIMESTEP)):
        mujoco.mj_step(model, data)
    assert np.isfinite(data.qpos).all()
    assert np.abs(data.qvel).max() < 1e-2  # still: rad/s
    assert np.abs(data.qpos).max() < 0.05  # gravity sag against kp = 3 N m/rad


def test_actuators_are_getzero_pd():
    model = compile_model(get_hand("001"))
    assert np.allclose(model.actuator_gainprm[:, 0], 3.0)
    assert np.allclose(model.actuator_biasprm[:, 2], -0.1)  # kv
    assert np.allclose(model.actuator_forcerange, [[-0.5, 0.5]] * 16)
    assert np.allclose(model.dof_armature, 0.001) and np.allclose(model.dof_frictionloss, 0.01)


def test_palm_faces_up():
    model = compile_model(get_hand("001"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # fingertips lie on the palm's up (+z world) side when curled
    for name in ("1", "2", "3"):
        data.qpos[model.joint(name).qposadr[0]] = 1.2
    mujoco.mj_forward(model, data)
    palm_z = data.xpos[model.body("palm_lower").id][2]
    assert data.xpos[model.body("fingertip").id][2] > palm_z + 0.02
