"""A hand variant with a 7.5 cm cube on its upturned palm, and the physics settings it runs under."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from lerobot_get.conventions import CONTROL_DT
from lerobot_get.hands.mjcf import build_spec
from lerobot_get.hands.spec import Hand

CUBE_SIZE = 0.075  # m, GET-Zero's cube edge
CUBE_MASS = 0.05  # kg, nominal (randomised per episode by the task)


@dataclass(frozen=True)
class Physics:
    """Solver settings. ``fast`` trains and evaluates; ``strict`` checks a policy does not exploit it."""

    timestep: float
    iterations: int
    ls_iterations: int
    cone: mujoco.mjtCone

    @property
    def substeps(self) -> int:
        return round(CONTROL_DT / self.timestep)


PHYSICS = {
    "fast": Physics(timestep=0.01, iterations=8, ls_iterations=8, cone=mujoco.mjtCone.mjCONE_PYRAMIDAL),
    "strict": Physics(timestep=0.005, iterations=30, ls_iterations=20, cone=mujoco.mjtCone.mjCONE_ELLIPTIC),
}


def build_scene(hand: Hand, physics: str = "fast") -> mujoco.MjSpec:
    if physics not in PHYSICS:
        raise ValueError(f"unknown physics setting {physics!r} (choose from {', '.join(PHYSICS)})")
    settings = PHYSICS[physics]
    spec = build_spec(hand)
    spec.option.timestep = settings.timestep
    spec.option.iterations = settings.iterations
    spec.option.ls_iterations = settings.ls_iterations
    spec.option.cone = settings.cone
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON

    # Where the palm's up face is: highest point of the palm geoms in the world, at zero pose.
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    palm_geoms = np.flatnonzero(model.geom_bodyid == model.body(hand.base_link).id)
    top = max(_geom_top(model, data, g) for g in palm_geoms)
    centre = data.geom_xpos[palm_geoms, :2].mean(axis=0)

    cube = spec.worldbody.add_body(name="cube", pos=[centre[0], centre[1], top + CUBE_SIZE / 2 + 0.002])
    cube.simple = 0  # its centre of mass is randomised per episode, away from the geometric centre
    cube.add_freejoint(name="cube")
    # priority 1: the cube's friction is used in every hand contact (MuJoCo otherwise takes the max
    # of the two geoms), so the randomised cube friction is the contact friction.
    cube.add_geom(name="cube", type=mujoco.mjtGeom.mjGEOM_BOX, size=[CUBE_SIZE / 2] * 3, mass=CUBE_MASS,
                  friction=[1.0, 0.005, 0.0001], priority=1, rgba=[0.2, 0.45, 0.85, 1.0])
    # Lights for env videos (no effect on physics).
    spec.worldbody.add_light(pos=[0.0, -0.3, 1.2], dir=[0.0, 0.25, -1.0], diffuse=[0.8, 0.8, 0.8])
    spec.worldbody.add_light(pos=[0.3, 0.3, 1.0], dir=[-0.3, -0.3, -1.0], diffuse=[0.4, 0.4, 0.4])
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    return spec


def _geom_top(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> float:
    """World-z of the highest point of a box geom (rbound-free, exact for boxes)."""
    rot = data.geom_xmat[geom].reshape(3, 3)
    return float(data.geom_xpos[geom, 2] + np.abs(rot[2]) @ model.geom_size[geom])
