"""The raw single-thread ``mj_step`` rate: what makes wall times from different machines comparable.

Expert training stamps :func:`machine_step_rate` into each manifest beside the CPU model and flags;
``lerobot-get bench sim`` (:mod:`lerobot_get.bench.sim`) divides batched rates by :func:`raw_step_rate`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import mujoco
import numpy as np

from lerobot_get.hands import get_hand
from lerobot_get.sim.batch import STATE, BatchSim
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.scene import PHYSICS, build_scene


def raw_step_rate(models: Sequence[mujoco.MjModel], state: np.ndarray, targets: np.ndarray, substeps: int,
                  seconds: float) -> float:
    """Single-thread mj_step/s, env after env, one simulated second each.

    Args:
        models: one compiled model per env.
        state: (n, nstate) full-physics states, ``models[i]`` starts each second at ``state[i]``.
        targets: (n, dof) PD targets (rad) held during that second.
        substeps: mj_steps per control step.
        seconds: wall time to measure for.

    Returns:
        mj_step calls per second. Like the batched path (``mujoco.rollout`` starts each control step
        cold), the solver's warm start is cleared every control step.
    """
    data = mujoco.MjData(models[0])
    steps, i, t0 = 0, 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        k = i % len(state)
        mujoco.mj_setState(models[k], data, state[k], STATE)
        data.ctrl[:] = targets[k]
        for _ in range(20):  # one second of the episode per grasp
            data.qacc_warmstart[:] = 0.0
            mujoco.mj_step(models[k], data, nstep=substeps)
        steps += 20 * substeps
        i += 1
    return steps / (time.perf_counter() - t0)


def machine_step_rate(seconds: float = 1.0) -> float:
    """This machine's raw single-thread mj_step/s on a fixed load: hand 001, fast physics, the unscaled
    cube held in 16 grasps, measured for ``seconds``."""
    hand = get_hand("001")
    model = build_scene(hand, "fast").compile()
    grasps = load_grasps(hand, "fast", threads=1, progress=False)[1.0][:16]
    sim = BatchSim(model, len(grasps), hand.joint_names, threads=1)
    sim.set_grasps(np.arange(len(grasps)), grasps)
    state = sim.state.copy()
    sim.close()
    return round(raw_step_rate([model] * len(state), state, grasps[:, : hand.dof], PHYSICS["fast"].substeps,
                               seconds), 1)
