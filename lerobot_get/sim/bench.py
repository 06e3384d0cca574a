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


def raw_step_rate(model, state: np.ndarray, targets: np.ndarray, substeps: int, seconds: float) -> float:
    """Single-thread mj_step/s on the same load. Like the batched path (``mujoco.rollout`` starts each
    control step cold), the solver's warm start is cleared every control step."""
    data = mujoco.MjData(model)
    steps, i, t0 = 0, 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        mujoco.mj_setState(model, data, state[i % len(state)], STATE)
        data.ctrl[:] = targets[i % len(state)]
        for _ in range(20):  # one second of the episode per grasp
            data.qacc_warmstart[:] = 0.0
            mujoco.mj_step(model, data, nstep=substeps)
        steps += 20 * substeps
        i += 1
    return steps / (time.perf_counter() - t0)


def batched_rate(model, hand, state, targets, envs: int, threads: int, substeps: int, seconds: float) -> float:
    """Control steps/s: each call advances every env by one control step (``substeps`` mj_steps)."""
    sim = BatchSim(model, envs, hand.joint_names, threads)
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


def reference_rate(seconds: float = 1.0) -> float:
    """This machine's raw single-thread mj_step/s on a fixed load (hand 001, fast physics, cube held): the
    number that makes wall times from different machines comparable (experts record it)."""
    hand = get_hand("001")
    model = build_scene(hand, "fast").compile()
    grasps = load_grasps(hand, "fast", threads=1, progress=False)[1.0][:16]
    sim = BatchSim(model, len(grasps), hand.joint_names, threads=1)
    sim.set_grasps(np.arange(len(grasps)), grasps)
    state = sim.state.copy()
    sim.close()
    return round(raw_step_rate(model, state, grasps[:, : hand.dof].copy(), PHYSICS["fast"].substeps, seconds), 1)


def bench_sim(hand_id: str = "001", envs=(1, 64, 256, 1024), threads=(1, 2), seconds: float = 2.0,
              physics: str = "fast") -> dict:
    hand = get_hand(hand_id)
    model = build_scene(hand, physics).compile()
    grasps = load_grasps(hand, physics, progress=False)[1.0][:64]
    sim = BatchSim(model, len(grasps), hand.joint_names, threads=1)
    sim.set_grasps(np.arange(len(grasps)), grasps)
    state, targets = sim.state.copy(), grasps[:, : hand.dof].copy()
    sim.close()
    substeps = PHYSICS[physics].substeps
    raw = raw_step_rate(model, state, targets, substeps, seconds)
    runs = []
    for n_threads in threads:
        for n_envs in envs:
            rate = batched_rate(model, hand, state, targets, n_envs, n_threads, substeps, seconds)
            runs.append({"envs": n_envs, "threads": n_threads, "control_steps_per_s": round(rate, 1),
                         "ratio": round(rate / (n_threads * raw / substeps), 3)})
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, state[0], STATE)
    mujoco.mj_forward(model, data)
    return {"hand": hand.id, "physics": physics, "load": "cube held in grasp-cache grasps", "contacts": int(data.ncon),
            "raw_steps_per_s": round(raw, 1), "substeps": substeps, "runs": runs}
