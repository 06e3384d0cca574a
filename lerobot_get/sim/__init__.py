"""MuJoCo in-hand cube rotation: scene, batched stepping, the GET-Zero task, grasp cache, metric, envs.

Depends only on ``lerobot_get.hands`` and ``lerobot_get.conventions``. ``scene`` builds hand + cube,
``batch`` steps many envs with ``mujoco.rollout``, ``task`` is the vectorised task (actions,
observations, reward, resets), ``grasps`` the per-hand start states, ``evaluate`` the deg/s metric
and baselines, ``gym_env`` / ``lerobot_env`` the gymnasium and LeRobot views, ``step_rate`` the raw
mj_step rate (the benchmark itself is ``lerobot_get.bench.sim``).
"""

import gymnasium as gym

if "lerobot_get/LeapCubeRotate-v0" not in gym.registry:
    # No TimeLimit here: the env truncates at its own ``episode_steps`` (LeRobot passes max_episode_steps).
    gym.register(id="lerobot_get/LeapCubeRotate-v0", entry_point="lerobot_get.sim.gym_env:LeapCubeRotateEnv")
