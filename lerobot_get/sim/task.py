"""GET-Zero's in-hand cube z-rotation task over a batch of envs: actions, observations, reward, resets.

Everything per control step is numpy over the env axis; only the envs being reset loop (to give their
cube its randomised size, mass and friction, in training one of a pool drawn when the task starts).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from lerobot_get.conventions import CONTROL_DT, PHASE_PERIOD_S, gait_phase, next_target
from lerobot_get.hands.spec import Hand
from lerobot_get.sim.batch import MAX_QVEL, BatchSim
from lerobot_get.sim.scene import PHYSICS, build_scene

SCALE_BUCKETS = (0.9, 0.95, 1.0, 1.05, 1.1)  # cube scales of the grasp cache; env i uses bucket i % 5
NOMINAL_SCALE = 1.0  # the real cube's (CUBE_SIZE): every env's bucket when randomisation is off
# Training draws its cubes from a pool this size per bucket (``Randomization.cubes_per_scale``).
TRAINING_CUBES_PER_SCALE = 16
SKIP_AFTER_RESET = 3  # control steps after a reset not counted by the metric (GET-Zero)


@dataclass
class RewardWeights:
    """r = yaw_rate·clip(Δyaw/dt) + drop·[dropped] + cube_linvel·|v|₁ + pose·Σ(q−q₀)² + torque·Στ².

    Every term is bounded: the yaw rate by its clip, |v|₁ by ``cube_linvel_cap``, the pose term by
    the joint limits and the torque term by the actuators' force range.
    """

    yaw_rate: float = 1.25
    yaw_rate_clip: float = 0.25  # rad/s
    drop: float = -10.0
    cube_linvel: float = -0.3
    cube_linvel_cap: float = 1.0  # m/s, on |v|₁
    pose: float = -0.1
    torque: float = -0.1


PD_GAINS_GET_ZERO = {"p_gain": (2.9 / 3, 3.1 / 3), "d_gain": (0.9, 1.1)}  # randomizePDGains while demos are logged


@dataclass
class Randomization:
    """Per-episode cube randomisation (GET-Zero), and the training-only random pushes on the cube.

    ``cubes_per_scale`` None: each episode draws its cube afresh, as GET-Zero does (evaluation, demos).
    N: each scale bucket has N cubes drawn from the same ranges when the task starts, and each episode
    takes one of its bucket's at random; envs holding the same cube share a model, which keeps the
    models in the core's cache (expert training, ``TRAINING_CUBES_PER_SCALE``: 4-10% of the batched
    rate, docs/simulator.md).
    """

    enabled: bool = True
    cubes_per_scale: int | None = None
    scale_jitter: float = 0.025  # ± around the env's bucket scale
    mass: tuple[float, float] = (0.01, 0.25)  # kg
    friction: tuple[float, float] = (0.3, 3.0)
    com: float = 0.01  # m, ± per axis
    # factors on each joint's P and D gain, drawn per episode and joint; (1, 1) leaves the gains as built.
    # GET-Zero's demos: P 2.9-3.1 and D 0.09-0.11 around 3 and 0.1 (PD_GAINS_GET_ZERO).
    p_gain: tuple[float, float] = (1.0, 1.0)
    d_gain: tuple[float, float] = (1.0, 1.0)
    pushes: bool = False
    push_probability: float = 0.25  # per control step
    push_scale: float = 10.0  # force ~ N(0, 1)·mass·push_scale, per axis
    push_decay: float = 0.9  # per push_decay_interval
    push_decay_interval: float = 0.08  # s
    # GET-Zero (Isaac Gym) applies the push for one 1/120 s physics step per control step; the same
    # impulse spread over our whole control step is the force times this.
    push_duty: float = (1 / 120) / CONTROL_DT


@dataclass
class TaskConfig:
    physics: str = "fast"
    episode_steps: int = 400  # 20 s at 20 Hz
    history: int = 3  # control steps stacked in the expert observation
    phase_period: float = PHASE_PERIOD_S  # s
    drop_height: float = 0.4  # world z of the cube centre below which it counts as dropped (palm at 0.5)
    lost_distance: float = 0.3  # m between cube and palm beyond which the cube is off the hand: dropped
    max_qvel: float = MAX_QVEL  # |qvel| beyond this is a blow-up
    reward: RewardWeights = field(default_factory=RewardWeights)
    randomization: Randomization = field(default_factory=Randomization)


class CubeRotation:
    """``num_envs`` envs of one hand rotating a cube about world z (positive = counter-clockwise).

    ``step(action)`` takes actions in [-1, 1] per present joint (motor-id order) and, by default,
    resets finished envs in the same step: the observation it returns is then the new episode's first.
    """

    def __init__(self, hand: Hand, grasps: dict[float, np.ndarray], num_envs: int, config: TaskConfig | None = None,
                 seed: int = 0, threads: int = 2, auto_reset: bool = True):
        self.hand = hand
        self.config = config or TaskConfig()
        self.num_envs = num_envs
        self.auto_reset = auto_reset
        self.rng = np.random.default_rng(seed)
        self.model = build_scene(hand, self.config.physics).compile()
        self.sim = BatchSim(self.model, num_envs, hand.joint_names, threads)
        self.substeps = PHYSICS[self.config.physics].substeps
        m = self.model
        self.dof = hand.dof
        self.lower, self.upper = hand.lower, hand.upper
        sim = self.sim
        self.q_index, self.qd_index = sim.q_index, sim.qd_index
        self.cube_pos_index, self.cube_quat_index = sim.cube_pos_index, sim.cube_quat_index
        self.cube_vel_index = sim.cube_vel_index
        actuators = [m.actuator(n).id for n in hand.joint_names]
        self.kp_built, self.kv_built = m.actuator_gainprm[actuators, 0], -m.actuator_biasprm[actuators, 2]
        # (envs, dof): each env's gains, its own where the randomisation draws them
        self.kp, self.kv = np.tile(self.kp_built, (num_envs, 1)), np.tile(self.kv_built, (num_envs, 1))
        self.torque_limit = m.actuator_forcerange[actuators, 1]
        data = mujoco.MjData(m)
        mujoco.mj_forward(m, data)
        self.palm_pos = data.body(hand.base_link).xpos.copy()
        self.palm_rot = data.body(hand.base_link).xmat.reshape(3, 3).copy()  # palm frame -> world

        self.grasps = {s: np.asarray(grasps[s]) for s in SCALE_BUCKETS}
        width = hand.dof + 7
        for s, g in self.grasps.items():
            if g.ndim != 2 or g.shape[1] != width or len(g) == 0:
                raise ValueError(f"grasp cache for cube scale {s}: expected a non-empty (n, {width}) array, "
                                 f"got {g.shape}")
        # env i takes bucket i % 5, so a batch holds every cube size; a cube that is not randomised is the real one
        self.bucket = np.array([SCALE_BUCKETS[i % len(SCALE_BUCKETS)] if self.config.randomization.enabled
                                else NOMINAL_SCALE for i in range(num_envs)])
        self.cubes = self._draw_cubes()

        n = num_envs
        self.target = np.zeros((n, self.dof))
        self.q_init = np.zeros((n, self.dof))
        self.progress = np.zeros(n, dtype=np.int64)
        self.history = np.zeros((n, self.config.history, 2 * self.dof + 2))
        self.cube_quat_prev = np.zeros((n, 4))
        self.cube_force = np.zeros((n, 3))
        self.cube_scale = np.ones(n)
        self.cube_mass = np.zeros(n)
        self.cube_friction = np.zeros(n)
        self.yaw_rate = np.zeros(n)
        self.torque = np.zeros((n, self.dof))
        self.episode_yaw = np.zeros(n)  # rad, counted steps only
        self.episode_return = np.zeros(n)
        self.divergences = 0
        self.reset()

    # --- observations -------------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        return self.sim.state[:, self.q_index]

    @property
    def qd(self) -> np.ndarray:
        return self.sim.state[:, self.qd_index]

    @property
    def cube_pos(self) -> np.ndarray:
        return self.sim.state[:, self.cube_pos_index]

    @property
    def cube_quat(self) -> np.ndarray:
        return self.sim.state[:, self.cube_quat_index]

    @property
    def phase(self) -> np.ndarray:
        return gait_phase(self.progress, self.config.phase_period)

    def q_normalized(self) -> np.ndarray:
        return 2 * (self.q - self.lower) / (self.upper - self.lower) - 1

    def _frame(self) -> np.ndarray:
        return np.concatenate([self.q_normalized(), self.target, self.phase], axis=1)

    def observation(self) -> np.ndarray:
        """Expert observation (envs, history·(2·dof+2)): oldest step first, each [q in [-1,1], target rad, sin, cos]."""
        return self.history.reshape(self.num_envs, -1).copy()

    def critic_observation(self) -> np.ndarray:
        """Privileged critic input: the expert observation plus cube state, joint velocities and cube parameters."""
        vel = self.sim.state[:, self.cube_vel_index]
        return np.concatenate([
            self.observation(), (self.cube_pos - self.palm_pos) @ self.palm_rot, self.cube_quat, np.clip(vel, -10, 10),
            np.clip(self.qd, -20, 20), self.torque, self.yaw_rate[:, None],
            np.stack([self.cube_scale, self.cube_mass, self.cube_friction], axis=1),
        ], axis=1)

    # --- stepping -----------------------------------------------------------------------------
    def step(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One control step. Returns (obs, reward, terminated, truncated, info); info holds per-env arrays."""
        cfg, rand = self.config, self.config.randomization
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (self.num_envs, self.dof):
            raise ValueError(f"action must have shape ({self.num_envs}, {self.dof}), got {action.shape}")
        self.target = next_target(self.target, action, self.lower, self.upper)
        if rand.enabled and rand.pushes:
            self.cube_force *= rand.push_decay ** (CONTROL_DT / rand.push_decay_interval)
            push = self.rng.random(self.num_envs) < rand.push_probability
            fresh = self.rng.standard_normal((self.num_envs, 3)) * (self.cube_mass * rand.push_scale)[:, None]
            self.cube_force[push] = fresh[push]
        diverged = self.sim.step(self.target, self.cube_force * rand.push_duty, self.substeps, cfg.max_qvel)
        self.progress += 1
        state = self.sim.state

        quat = self.cube_quat
        self.yaw_rate = np.where(diverged, 0.0, yaw_delta(self.cube_quat_prev, quat) / CONTROL_DT)
        self.cube_quat_prev = quat.copy()
        q, qd = self.q, self.qd
        self.torque = np.clip(self.kp * (self.target - q) - self.kv * qd, -self.torque_limit, self.torque_limit)
        lost = np.linalg.norm(self.cube_pos - self.palm_pos, axis=1) > cfg.lost_distance
        dropped = ((self.cube_pos[:, 2] < cfg.drop_height) | lost) & ~diverged
        terms = self.reward_terms(self.yaw_rate, dropped | diverged, state[:, self.cube_vel_index[:3]], q, self.torque)
        for name, term in terms.items():  # a blown-up state's terms mean nothing: only the drop penalty counts
            terms[name] = np.where(diverged, cfg.reward.drop if name == "drop" else 0.0, term)
        reward = sum(terms.values())

        counted = self.progress > SKIP_AFTER_RESET
        yaw_step = np.where(counted & ~diverged, self.yaw_rate * CONTROL_DT, 0.0)
        self.episode_yaw += yaw_step
        self.episode_return += reward
        terminated = dropped | diverged
        truncated = (self.progress >= cfg.episode_steps) & ~terminated
        self.divergences += int(diverged.sum())
        info = {"yaw_step": yaw_step, "dropped": dropped, "diverged": diverged, "terms": terms,
                "is_success": self.episode_yaw >= 2 * np.pi, "episode_yaw": self.episode_yaw.copy(),
                "episode_return": self.episode_return.copy(), "episode_length": self.progress.copy()}
        self.history = np.concatenate([self.history[:, 1:], self._frame()[:, None]], axis=1)
        done = terminated | truncated
        if self.auto_reset and done.any():
            self.reset(np.flatnonzero(done))
        return self.observation(), reward, terminated, truncated, info

    def reward_terms(self, yaw_rate, dropped, cube_linvel, q, torque) -> dict[str, np.ndarray]:
        w = self.config.reward
        return {
            "yaw_rate": w.yaw_rate * np.clip(yaw_rate, -w.yaw_rate_clip, w.yaw_rate_clip),
            "drop": w.drop * dropped.astype(np.float64),
            "cube_linvel": w.cube_linvel * np.minimum(np.abs(cube_linvel).sum(axis=1), w.cube_linvel_cap),
            "pose": w.pose * ((q - self.q_init) ** 2).sum(axis=1),
            "torque": w.torque * (torque**2).sum(axis=1),
        }

    # --- resets -------------------------------------------------------------------------------
    def _draw_cubes(self) -> dict[float, list[tuple[float, float, float, np.ndarray]]]:
        """Per scale bucket, ``cubes_per_scale`` cubes (scale, mass kg, friction, COM offset m (3,)) from the
        randomisation's ranges; none when it is off or draws a fresh cube every episode."""
        rand = self.config.randomization
        if not rand.enabled or rand.cubes_per_scale is None:
            return {}
        if rand.cubes_per_scale < 1:
            raise ValueError(f"randomization.cubes_per_scale must be at least 1, got {rand.cubes_per_scale}")
        return {bucket: [(bucket + self.rng.uniform(-rand.scale_jitter, rand.scale_jitter),
                          self.rng.uniform(*rand.mass), self.rng.uniform(*rand.friction),
                          self.rng.uniform(-rand.com, rand.com, 3)) for _ in range(rand.cubes_per_scale)]
                for bucket in SCALE_BUCKETS}

    def reset(self, envs: np.ndarray | None = None) -> np.ndarray:
        """Start new episodes in ``envs`` (all by default) from grasp-cache states; returns the observation."""
        envs = np.arange(self.num_envs) if envs is None else np.asarray(envs, dtype=np.int64)
        rand = self.config.randomization
        draw_pd = rand.enabled and (rand.p_gain, rand.d_gain) != ((1.0, 1.0), (1.0, 1.0))
        rows = []
        for i in envs:
            bucket = self.bucket[i]
            if not rand.enabled:
                scale, mass, friction, com = bucket, 0.05, 1.0, np.zeros(3)
            elif self.cubes:  # the training pool
                scale, mass, friction, com = self.cubes[bucket][self.rng.integers(len(self.cubes[bucket]))]
            else:
                scale = bucket + self.rng.uniform(-rand.scale_jitter, rand.scale_jitter)
                mass = self.rng.uniform(*rand.mass)
                friction = self.rng.uniform(*rand.friction)
                com = self.rng.uniform(-rand.com, rand.com, 3)
            pd_scale = None
            if draw_pd:
                pd_scale = np.stack([self.rng.uniform(*rand.p_gain, self.dof),
                                     self.rng.uniform(*rand.d_gain, self.dof)])
                self.kp[i], self.kv[i] = self.kp_built * pd_scale[0], self.kv_built * pd_scale[1]
            self.sim.set_cube(i, scale, mass, friction, com, pd_scale)
            self.cube_scale[i], self.cube_mass[i], self.cube_friction[i] = scale, mass, friction
            grasps = self.grasps[bucket]
            rows.append(grasps[self.rng.integers(len(grasps))])
        if len(envs):
            self.sim.set_grasps(envs, np.stack(rows))
        # Settled grasps can sit a hair past a joint limit (soft limits): targets stay inside.
        self.q_init[envs] = self.sim.state[envs][:, self.q_index]
        self.target[envs] = np.clip(self.q_init[envs], self.lower, self.upper)
        self.cube_quat_prev[envs] = self.sim.state[envs][:, self.cube_quat_index]
        self.cube_force[envs] = 0.0
        self.progress[envs] = 0
        self.episode_yaw[envs] = 0.0
        self.episode_return[envs] = 0.0
        self.yaw_rate[envs] = 0.0
        self.torque[envs] = 0.0
        self.history[envs] = self._frame()[envs][:, None]  # history flushed with the first frame
        return self.observation()

    def close(self) -> None:
        self.sim.close()


def yaw_delta(quat_prev: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """Yaw (rad) of the world-frame rotation from ``quat_prev`` to ``quat`` (w, x, y, z), in (-π, π]."""
    w1, x1, y1, z1 = quat.T
    w0, x0, y0, z0 = quat_prev.T * np.array([1.0, -1.0, -1.0, -1.0])[:, None]  # conjugate
    w = w1 * w0 - x1 * x0 - y1 * y0 - z1 * z0
    x = w1 * x0 + x1 * w0 + y1 * z0 - z1 * y0
    y = w1 * y0 - x1 * z0 + y1 * w0 + z1 * x0
    z = w1 * z0 + x1 * y0 - y1 * x0 + z1 * w0
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
