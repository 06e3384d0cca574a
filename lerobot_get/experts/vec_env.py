"""The cube-rotation task as an rsl-rl ``VecEnv`` (TensorDict observations, same-step auto-reset)."""

from __future__ import annotations

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from lerobot_get.conventions import CONTROL_DT
from lerobot_get.sim.task import CubeRotation


class RotationVecEnv(VecEnv):
    """Observation groups: ``policy`` (the expert's proprioception) and ``critic`` (privileged).

    ``policy`` is (envs, 3 * (2 * dof + 2)): 3 steps of joint angles (rad), PD targets (rad) and the
    gait clock (sin, cos), as on the real hand; ``critic`` adds the cube's pose and velocities, joint
    velocities and torques, and the cube's parameters. A step auto-resets the envs it ends (same step).

    Args:
        task: the batched cube-rotation task (its ``num_envs`` envs of one hand).
    """

    def __init__(self, task: CubeRotation):
        self.task = task
        self.num_envs = task.num_envs
        self.num_actions = task.dof
        self.max_episode_length = task.config.episode_steps
        self.device = "cpu"
        self.cfg = {"hand": task.hand.id, "num_envs": task.num_envs, "physics": task.config.physics}
        self.yaw_sum = 0.0  # rad over counted env-steps since the last read, for progress displays
        self.yaw_steps = 0

    @property
    def episode_length_buf(self) -> torch.Tensor:
        """(envs,) control steps into each env's episode; shares memory with the task's step counter, so
        it is always current."""
        return torch.from_numpy(self.task.progress)

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        """Set the envs' step counters (rsl-rl randomises them at start), clipped to [0, episode_steps - 1].

        Args:
            value: (envs,) steps.
        """
        self.task.progress[:] = np.clip(value.cpu().numpy(), 0, self.max_episode_length - 1)

    def get_observations(self) -> TensorDict:
        """The current observations.

        Returns:
            TensorDict of batch size (envs,): ``policy`` and ``critic``, float32.
        """
        return self._observations(self.task.observation())

    def _observations(self, obs: np.ndarray) -> TensorDict:
        return TensorDict(
            {"policy": torch.from_numpy(obs).float(),
             "critic": torch.from_numpy(self.task.critic_observation()).float()},
            batch_size=[self.num_envs],
        )

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        """One control step (50 ms) of every env.

        Args:
            actions: (envs, dof) delta actions, clipped here to [-1, 1] (1 = 1/24 rad of PD target).

        Returns:
            (observations, rewards (envs,) float32, dones (envs,) long: ended by a drop or by time,
            extras): ``extras["time_outs"]`` (envs,) bool marks the time-limit ends, ``extras["log"]`` the
            mean yaw rate (deg/s), drops per env-step, divergences and each reward term for tensorboard.
        """
        action = actions.detach().clamp(-1.0, 1.0).cpu().numpy()
        obs, reward, terminated, truncated, info = self.task.step(action)
        self.yaw_sum += float(info["yaw_step"].sum())
        self.yaw_steps += self.num_envs
        extras = {
            "time_outs": torch.from_numpy(truncated),
            "log": {
                "Env/yaw_rate_deg_per_s": float(np.degrees(info["yaw_step"].mean() / CONTROL_DT)),
                "Env/drops_per_env_step": float(info["dropped"].mean()),
                "Env/divergences_total": float(self.task.divergences),
                **{f"Env/reward_{k}": float(v.mean()) for k, v in info["terms"].items()},
            },
        }
        dones = torch.from_numpy(terminated | truncated).long()
        return self._observations(obs), torch.from_numpy(reward).float(), dones, extras

    def take_yaw_rate(self) -> float:
        """The training yaw rate for progress displays, and start counting afresh.

        Returns:
            The mean cube yaw rate over every env-step since the last call, deg/s.
        """
        rate = np.degrees(self.yaw_sum / max(self.yaw_steps, 1) / CONTROL_DT)
        self.yaw_sum, self.yaw_steps = 0.0, 0
        return float(rate)
