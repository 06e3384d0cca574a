"""The paper's metric: cube yaw rate in deg/s over a batch of envs (GET-Zero protocol), and baselines.

100 envs x 500 control steps by default, domain randomisation on, pushes off, episodes reset at 400
steps and on drops; the cumulative finite-difference yaw skips the first 3 steps after each reset.
"""

from __future__ import annotations

from typing import Callable, Protocol

import numpy as np
from tqdm import tqdm

from lerobot_get.conventions import CONTROL_DT
from lerobot_get.hands.spec import Hand, base_hand
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.render import TaskRenderer
from lerobot_get.sim.task import CubeRotation, Randomization, TaskConfig


class Policy(Protocol):
    def __call__(self, obs: np.ndarray) -> np.ndarray: ...


class ZeroPolicy:
    """Holds the PD targets where the episode started: the cube should stay put (about 0 deg/s)."""

    def __init__(self, env: CubeRotation):
        self.shape = (env.num_envs, env.dof)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros(self.shape)


class GaitPolicy:
    """Open-loop periodic finger gait: each finger's tip circles (side joint and flexion joints in
    quadrature) around its start pose, fingers a third of a period apart, the thumb in counter-phase.
    A sanity baseline for the metric, not a good controller."""

    def __init__(self, env: CubeRotation, period: float = 1.0, side: float = -0.25, flex: float = 0.2):
        self.env = env
        base = base_hand()
        offsets = {"index": 0.0, "middle": 2 * np.pi / 3, "ring": 4 * np.pi / 3, "thumb": np.pi}
        self.offset = np.array([offsets[base.finger_of_joint(j)] for j in env.hand.joint_names])
        self.amplitude_sin = np.where(env.hand.flexion_mask == 0, side, 0.0)
        self.amplitude_cos = np.where(env.hand.flexion_mask == 1, flex, 0.0)
        self.omega = 2 * np.pi / period

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        env = self.env
        angle = self.omega * (env.progress[:, None] + 1) * CONTROL_DT + self.offset
        desired = env.q_init + self.amplitude_sin * np.sin(angle) + self.amplitude_cos * (np.cos(angle) - 1)
        return np.clip((desired - env.target) * 24, -1.0, 1.0)


BASELINES: dict[str, Callable[[CubeRotation], Policy]] = {"zero": ZeroPolicy, "gait": GaitPolicy}


def evaluate(hand: Hand, make_policy: Callable[[CubeRotation], Policy], envs: int = 100, steps: int = 500,
             seed: int = 0, physics: str = "fast", threads: int = 2, progress: bool = True,
             frames: list | None = None, max_frames: int = 200) -> dict:
    """Run ``envs`` x ``steps`` control steps; deterministic given ``seed``. If ``frames`` is a list,
    pictures of env 0 for the first ``max_frames`` steps are appended to it."""
    if envs < 1 or steps <= 3:
        raise ValueError(f"need envs >= 1 and steps > 3, got envs {envs}, steps {steps}")
    config = TaskConfig(physics=physics, randomization=Randomization(enabled=True, pushes=False))
    env = CubeRotation(hand, load_grasps(hand, physics, threads=threads, progress=progress), envs, config,
                       seed=seed, threads=threads)
    yaw = drops = successes = episodes = 0.0
    renderer = None
    try:
        policy = make_policy(env)
        obs = env.observation()
        renderer = TaskRenderer(env) if frames is not None else None
        for _ in tqdm(range(steps), desc=f"eval {hand.id}", unit="step", disable=None if progress else True,
                      leave=False):
            obs, _, terminated, truncated, info = env.step(policy(obs))
            yaw += info["yaw_step"].sum()
            drops += info["dropped"].sum()
            done = terminated | truncated
            episodes += done.sum()
            successes += info["is_success"][done].sum()
            if done.any() and hasattr(policy, "reset"):
                policy.reset(np.flatnonzero(done))
            if renderer is not None and len(frames) < max_frames:
                frames.append(renderer())
    finally:
        if renderer is not None:
            renderer.close()
        env.close()
    seconds = steps * CONTROL_DT
    return {"hand": hand.id, "deg_per_s": round(float(np.degrees(yaw / envs / seconds)), 3),
            "drops_per_min": round(float(drops / envs / (seconds / 60)), 3), "envs": envs, "steps": steps,
            "seed": seed, "physics": physics, "finished_episodes": int(episodes),
            "success_rate": round(float(successes / episodes), 3) if episodes else None,
            "divergences": env.divergences}
