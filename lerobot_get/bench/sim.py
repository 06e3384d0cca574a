"""``lerobot-get bench sim``: batched control-step throughput beside the raw single-thread mj_step rate.

Both are measured on the task's own batch (``CubeRotation``: grasp-cache grasps with fingertip, palm and
finger-finger contacts live, its randomised cubes and the models they share, PD targets at the grasp),
the raw rate in short runs alternating with the batched ones and on the same envs, so that the ratio is
the batching's overhead alone and not the machine's drift (a shared host's raw rate can move by a third
within a minute: docs/simulator.md, "Performance") or another cube's physics.
"""

from __future__ import annotations

import time
from contextlib import closing

import mujoco
import numpy as np

from lerobot_get.hands import get_hand
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.scene import PHYSICS
from lerobot_get.sim.step_rate import raw_step_rate
from lerobot_get.sim.task import TRAINING_CUBES_PER_SCALE, CubeRotation, Randomization, TaskConfig


def batched_rate(task: CubeRotation, seconds: float) -> float:
    """Control steps/s of ``task``'s batch: each call advances every env one control step at its PD targets,
    and every 20 calls (a second of sim time) the envs go back to their grasps, like episode resets."""
    sim = task.sim
    start, ctrl = sim.state.copy(), task.target.copy()
    calls, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds or calls < 2:
        sim.step(ctrl, None, task.substeps)
        calls += 1
        if calls % 20 == 0:
            sim.state[:] = start
    rate = calls * task.num_envs / (time.perf_counter() - t0)
    sim.state[:] = start
    return rate


def raw_load(task: CubeRotation, envs: int = 64) -> tuple[list[mujoco.MjModel], np.ndarray, np.ndarray]:
    """``raw_step_rate``'s share of ``task``'s batch: up to ``envs`` envs spread over its cube buckets, as
    (models, full-physics states (n, nstate), PD targets (n, dof))."""
    sample = np.unique(np.linspace(0, task.num_envs - 1, envs).astype(int))
    return [task.sim.models[i] for i in sample], task.sim.state[sample], task.target[sample]


def batch_ratio(task: CubeRotation, threads: int, seconds: float, slices: int = 4) -> dict:
    """The batched rate of ``task`` (stepped on ``threads`` threads) as a fraction of ``threads`` x the raw
    rate on up to 64 of its envs, spread over its cube buckets. The two alternate in ``slices`` short runs
    (``seconds`` of batched stepping in all, half that raw), so both see the same machine speed."""
    models, state, targets = raw_load(task)
    raws, rates = [], []
    for _ in range(slices):
        raws.append(raw_step_rate(models, state, targets, task.substeps, seconds / 2 / slices))
        rates.append(batched_rate(task, seconds / slices))
    raw, rate = float(np.mean(raws)), float(np.mean(rates))
    return {"raw_steps_per_s": round(raw, 1), "control_steps_per_s": round(rate, 1),
            "ratio": round(rate / (threads * raw / task.substeps), 3)}


def bench_sim(hand_id: str = "001", envs=(1, 64, 256, 1024), threads=(1, 2), seconds: float = 2.0,
              physics: str = "fast") -> dict:
    hand = get_hand(hand_id)
    grasps = load_grasps(hand, physics, progress=False)
    # the expert trainer's cubes (a pool, shared models): the load every training step runs
    config = TaskConfig(physics=physics, randomization=Randomization(cubes_per_scale=TRAINING_CUBES_PER_SCALE))
    runs = []
    for n_threads in threads:
        for n_envs in envs:
            with closing(CubeRotation(hand, grasps, n_envs, config, seed=0, threads=n_threads)) as task:
                runs.append({"envs": n_envs, "threads": n_threads, **batch_ratio(task, n_threads, seconds)})
    return {"hand": hand.id, "physics": physics,
            "load": "the training task's batch: grasp-cache grasps, pooled randomised cubes, PD targets at the grasp",
            "raw_steps_per_s": float(np.median([r["raw_steps_per_s"] for r in runs])),
            "substeps": PHYSICS[physics].substeps, "runs": runs}
