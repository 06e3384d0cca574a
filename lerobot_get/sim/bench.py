"""``lerobot-get bench sim``: batched control-step throughput beside the raw single-thread mj_step rate.

Both are measured on the task's real load: the cube held in grasp-cache grasps (fingertips, palm and
finger-finger contacts live), PD targets at the grasp, the same model, in the same run.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from lerobot_get.hands import get_hand
from lerobot_get.sim.batch import STATE, BatchSim
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.scene import PHYSICS, build_scene


def grasp_states(model: mujoco.MjModel, hand, grasps: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, nstate) full-physics states and (n, nu) targets from the first ``n`` grasps (cycled)."""
    rows = grasps[np.arange(n) % len(grasps)]
    data = mujoco.MjData(model)
    state = np.empty((n, mujoco.mj_stateSize(model, STATE)))
    mujoco.mj_getState(model, data, state[0], STATE)
    state[:] = state[0]
    q_index = 1 + np.array([model.jnt_qposadr[model.joint(j).id] for j in hand.joint_names])
    cube = 1 + model.jnt_qposadr[model.joint("cube").id]
    state[:, q_index] = rows[:, : hand.dof]
    state[:, cube : cube + 7] = rows[:, hand.dof :]
    return state, rows[:, : hand.dof].copy()


def raw_step_rate(model, state: np.ndarray, targets: np.ndarray, substeps: int, seconds: float) -> float:
    data = mujoco.MjData(model)
    steps, i, t0 = 0, 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        mujoco.mj_setState(model, data, state[i % len(state)], STATE)
        data.ctrl[:] = targets[i % len(state)]
        mujoco.mj_step(model, data, nstep=20 * substeps)  # one second of the episode per grasp
        steps += 20 * substeps
        i += 1
    return steps / (time.perf_counter() - t0)


def batched_rate(model, state, targets, envs: int, threads: int, substeps: int, seconds: float) -> float:
    """Control steps/s: each call advances every env by one control step (``substeps`` mj_steps)."""
    sim = BatchSim(model, envs, threads)
    start = np.resize(state, (envs, state.shape[1]))
    ctrl = np.resize(targets, (envs, targets.shape[1]))
    sim.state[:] = start
    calls, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds or calls < 2:
        sim.step(ctrl, None, substeps)
        calls += 1
        if calls % 20 == 0:  # back to fresh grasps every second of sim time, like episode resets
            sim.state[:] = start
    rate = calls * envs / (time.perf_counter() - t0)
    sim.close()
    return rate


def bench_sim(hand_id: str = "001", envs=(1, 64, 256, 1024), threads=(1, 2), seconds: float = 2.0,
              physics: str = "fast") -> dict:
    hand = get_hand(hand_id)
    model = build_scene(hand, physics).compile()
    grasps = load_grasps(hand, physics, progress=False)[1.0]
    state, targets = grasp_states(model, hand, grasps, min(len(grasps), 64))
    substeps = PHYSICS[physics].substeps
    raw = raw_step_rate(model, state, targets, substeps, seconds)
    runs = []
    for n_threads in threads:
        for n_envs in envs:
            rate = batched_rate(model, state, targets, n_envs, n_threads, substeps, seconds)
            runs.append({"envs": n_envs, "threads": n_threads, "control_steps_per_s": round(rate, 1),
                         "ratio": round(rate / (n_threads * raw / substeps), 3)})
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, state[0], STATE)
    mujoco.mj_forward(model, data)
    return {"hand": hand.id, "physics": physics, "load": "cube held in grasp-cache grasps", "contacts": int(data.ncon),
            "raw_steps_per_s": round(raw, 1), "substeps": substeps, "runs": runs}
