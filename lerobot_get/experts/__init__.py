"""Per-hand PPO experts (rsl-rl-lib) on the batched simulator: train, farm many hands, load for eval.

Depends on ``lerobot_get.hands`` and ``lerobot_get.sim``. ``vec_env`` adapts the task to rsl-rl's
``VecEnv``, ``train`` runs one resumable training, ``policy`` loads a shipped expert, ``farm`` trains
many hands and seeds.
"""
