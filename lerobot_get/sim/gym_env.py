"""A single-env gymnasium view of the task (``lerobot_get/LeapCubeRotate-v0``), in the shared schema.

Observations and actions use 16 fixed slots, one per LEAP motor id ("0".."15"), so every hand
variant has the same spaces; ``joint_mask`` says which slots the hand has and ``hand_index`` which
hand it is (:func:`lerobot_get.hands.hand_code`), so a policy can look up the hand's structure. The schema
is the one the demonstration datasets record (keys become ``observation.<key>`` in LeRobot; ``agent_pos`` becomes
``observation.state``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from lerobot_get.conventions import (
    CONTROL_DT,
    ENV_KEYS,
    FPS,
    OBSERVATION_FEATURES,
    SLOTS,
    TASK_DESCRIPTION,
    from_slots,
    slot_index,
    to_slots,
)
from lerobot_get.hands import get_hand, hand_code
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.render import TaskRenderer
from lerobot_get.sim.scene import PHYSICS
from lerobot_get.sim.task import SCALE_BUCKETS, CubeRotation, Randomization, TaskConfig

# "task": the RL training reward; "deg_per_s": the paper's metric per episode, so that lerobot-eval's
# avg_sum_reward reads as deg/s (an episode that drops keeps the yaw it made, over the full episode).
REWARDS = ("task", "deg_per_s")


class LeapCubeRotateEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": FPS}

    def __init__(self, hand: str = "001", physics: str = "fast", randomize: bool = True, pushes: bool = False,
                 episode_steps: int = 400, render_mode: str | None = None, width: int = 320, height: int = 240,
                 reward: str = "task"):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {', '.join(REWARDS)}, got {reward!r}")
        self.reward = reward
        if physics not in PHYSICS:
            raise ValueError(f"unknown physics setting {physics!r} (choose from {', '.join(PHYSICS)})")
        self.hand = get_hand(hand)
        self._max_episode_steps = episode_steps
        self.config = TaskConfig(physics=physics, episode_steps=episode_steps,
                                 randomization=Randomization(enabled=randomize, pushes=pushes))
        self.render_mode, self.width, self.height = render_mode, width, height
        self.task_description = self.task = TASK_DESCRIPTION
        self.slots = slot_index(self.hand)
        self.joint_mask = to_slots(np.ones(len(self.slots)), self.slots)
        self.hand_index = np.array([hand_code(self.hand.id)], dtype=np.float32)
        angle = np.float32(np.pi)  # every LEAP joint range lies inside (-pi, pi)
        bounds = {"agent_pos": (-angle, angle), "pd_target": (-angle, angle), "phase": (-1.0, 1.0),
                  "joint_mask": (-1.0, 1.0), "hand_index": (0, 2e6)}
        self.observation_space = gym.spaces.Dict({
            key: gym.spaces.Box(*bounds[key], OBSERVATION_FEATURES[schema_key], dtype=np.float32)
            for key, schema_key in ENV_KEYS.items()})
        self.action_space = gym.spaces.Box(-1.0, 1.0, (SLOTS,), dtype=np.float32)
        self._task: CubeRotation | None = None  # built on first reset (async workers fork before)
        self._renderer = None

    def _make_task(self, seed: int) -> CubeRotation:
        grasps = load_grasps(self.hand, self.config.physics, threads=1, progress=False)
        return CubeRotation(self.hand, grasps, 1, self.config, seed=seed, threads=1, auto_reset=False)

    def _obs(self) -> dict[str, np.ndarray]:
        task = self._task
        return {"agent_pos": to_slots(task.q[0], self.slots), "pd_target": to_slots(task.target[0], self.slots),
                "phase": task.phase[0].astype(np.float32),
                "joint_mask": self.joint_mask.copy(), "hand_index": self.hand_index.copy()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if self._task is None:
            self._task = self._make_task(int(self.np_random.integers(2**31)))
        task = self._task
        if seed is not None:  # the same seed gives the same episode, first reset or not
            task.rng = np.random.default_rng(seed)
        if self.config.randomization.enabled:
            # A one-env task would hold bucket 0's small cube in every episode (env i uses bucket i % 5), so
            # lerobot-eval's episodes would all see a 0.9 cube: each episode takes a bucket instead.
            task.bucket[0] = SCALE_BUCKETS[task.rng.integers(len(SCALE_BUCKETS))]
        task.reset()
        return self._obs(), {"is_success": False}

    def step(self, action):
        if self._task is None:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, dtype=np.float64).reshape(-1)
        if action.shape != (SLOTS,):
            raise ValueError(f"action must have {SLOTS} values (one per motor id), got shape {action.shape}")
        _, reward, terminated, truncated, info = self._task.step(from_slots(action, self.slots)[None])
        if self.reward == "deg_per_s":  # an episode's sum is its yaw (deg) over the episode's full length (s)
            reward = np.degrees(info["yaw_step"]) / (self._max_episode_steps * CONTROL_DT)
        out = {"is_success": bool(info["is_success"][0]), "yaw_rate": float(self._task.yaw_rate[0]),
               "dropped": bool(info["dropped"][0]), "diverged": bool(info["diverged"][0])}
        return self._obs(), float(reward[0]), bool(terminated[0]), bool(truncated[0]), out

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._task is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            self._renderer = TaskRenderer(self._task, 0, self.width, self.height)
        return self._renderer()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._task is not None:
            self._task.close()
            self._task = None
