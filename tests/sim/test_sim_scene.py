"""The cube-on-palm scene: physics settings, the cube at rest on the palm, contact friction."""

import mujoco
import numpy as np
import pytest

from lerobot_get.hands import get_hand
from lerobot_get.sim.scene import CUBE_SIZE, PHYSICS, build_scene


def settled_state(model, seconds):
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=int(seconds / model.opt.timestep))
    return data


@pytest.mark.parametrize("hand_id, physics", [("001", "fast"), ("142", "fast"), ("605", "strict")])
def test_cube_rests_on_the_palm(hand_id, physics):
    model = build_scene(get_hand(hand_id), physics).compile()
    assert model.opt.timestep == PHYSICS[physics].timestep
    data = settled_state(model, seconds=2.0)
    cube = model.body("cube").id
    palm = model.body("palm_lower").id
    assert np.isfinite(data.qpos).all()
    assert np.linalg.norm(data.cvel[cube]) < 1e-2  # at rest
    assert data.xpos[palm, 2] < data.xpos[cube, 2] < data.xpos[palm, 2] + 0.05 + CUBE_SIZE  # on top of the palm
    assert any(model.geom_bodyid[c.geom1] == cube or model.geom_bodyid[c.geom2] == cube
               for c in data.contact[: data.ncon])


def test_cube_friction_wins_contacts():
    model = build_scene(get_hand("001")).compile()
    cube_geom = model.geom("cube").id
    assert model.geom_priority[cube_geom] > model.geom_priority[model.geom_bodyid != model.body("cube").id].max()


def test_unknown_physics_is_an_error():
    with pytest.raises(ValueError, match="unknown physics setting 'loose'"):
        build_scene(get_hand("001"), "loose")
