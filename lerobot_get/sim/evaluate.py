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


class HandsPolicy(Protocol):
    """Acts for the envs of several hands at once: one observation array per hand in, one action array
    per hand out; ``reset(hand_index, envs)`` (optional) starts new episodes in some envs of one hand."""

    def __call__(self, observations: list[np.ndarray]) -> list[np.ndarray]: ...


class PerHand:
    """Single-hand policies side by side, one call per hand (baselines, per-hand expert MLPs)."""

    def __init__(self, tasks: list[CubeRotation], make_policy: Callable[[CubeRotation], Policy]):
        self.policies = [make_policy(task) for task in tasks]

    def __call__(self, observations: list[np.ndarray]) -> list[np.ndarray]:
        return [policy(obs) for policy, obs in zip(self.policies, observations, strict=True)]

    def reset(self, hand_index: int, envs: np.ndarray) -> None:
        if hasattr(self.policies[hand_index], "reset"):
            self.policies[hand_index].reset(envs)


def evaluate(hand: Hand, make_policy: Callable[[CubeRotation], Policy], envs: int = 100, steps: int = 500,
             seed: int = 0, physics: str = "fast", threads: int = 2, progress: bool = True,
             frames: list | None = None, max_frames: int = 200) -> dict:
    """The metric for one hand: :func:`evaluate_many` of ``[hand]`` with ``make_policy(env)``'s policy.
    If ``frames`` is a list, pictures of env 0 for the first ``max_frames`` steps are appended to it."""
    return evaluate_many([hand], lambda tasks: PerHand(tasks, make_policy), envs, steps, seed, physics, threads,
                         progress, frames, max_frames)[0]


def evaluate_many(hands: list[Hand], make_policy: Callable[[list[CubeRotation]], HandsPolicy], envs: int = 100,
                  steps: int = 500, seed: int = 0, physics: str = "fast", threads: int = 2, progress: bool = True,
                  frames: list | None = None, max_frames: int = 200) -> list[dict]:
    """Run ``envs`` x ``steps`` control steps on each hand, every hand's envs stepped together and the
    policy called once per control step for all of them (GET takes mixed hands in one batch).

    Each hand has its own task built exactly as a one-hand evaluation builds it (its model, grasp cache,
    ``seed``, randomisation), so a hand's score does not depend on the hands beside it, except through
    the policy's arithmetic on a larger batch. Deterministic given ``seed``.

    Args:
        hands: the hands to score; one result dict per hand, in this order.
        make_policy: the tasks (one per hand) -> a :class:`HandsPolicy`.
        envs, steps: envs per hand and control steps (20 Hz) each runs.
        frames: if a list, pictures of the first hand's env 0 for the first ``max_frames`` steps are
            appended to it.
    """
    if envs < 1 or steps <= 3:
        raise ValueError(f"need envs >= 1 and steps > 3, got envs {envs}, steps {steps}")
    if not hands:
        raise ValueError("need at least one hand to evaluate")
    config = TaskConfig(physics=physics, randomization=Randomization(enabled=True, pushes=False))
    tasks: list[CubeRotation] = []
    n = len(hands)
    yaw, drops, successes, episodes = (np.zeros(n) for _ in range(4))
    renderer = None
    try:
        for hand in hands:
            tasks.append(CubeRotation(hand, load_grasps(hand, physics, threads=threads, progress=progress), envs,
                                      config, seed=seed, threads=threads))
        policy = make_policy(tasks)
        observations = [task.observation() for task in tasks]
        renderer = TaskRenderer(tasks[0]) if frames is not None else None
        desc = f"eval {hands[0].id}" if n == 1 else f"eval {n} hands"
        for _ in tqdm(range(steps), desc=desc, unit="step", disable=None if progress else True, leave=False):
            actions = policy(observations)
            for i, (task, action) in enumerate(zip(tasks, actions, strict=True)):
                observations[i], _, terminated, truncated, info = task.step(action)
                yaw[i] += info["yaw_step"].sum()
                drops[i] += info["dropped"].sum()
                done = terminated | truncated
                episodes[i] += done.sum()
                successes[i] += info["is_success"][done].sum()
                if done.any() and hasattr(policy, "reset"):
                    policy.reset(i, np.flatnonzero(done))
            if renderer is not None and len(frames) < max_frames:
                frames.append(renderer())
    finally:
        if renderer is not None:
            renderer.close()
        for task in tasks:
            task.close()
    seconds = steps * CONTROL_DT
    return [{"hand": hand.id, "deg_per_s": round(float(np.degrees(yaw[i] / envs / seconds)), 3),
             "drops_per_min": round(float(drops[i] / envs / (seconds / 60)), 3), "envs": envs, "steps": steps,
             "seed": seed, "physics": physics, "finished_episodes": int(episodes[i]),
             "success_rate": round(float(successes[i] / episodes[i]), 3) if episodes[i] else None,
             "divergences": task.divergences} for i, (hand, task) in enumerate(zip(hands, tasks, strict=True))]
