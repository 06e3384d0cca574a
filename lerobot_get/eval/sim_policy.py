"""The policies ``lerobot-get eval`` scores: a LeRobot checkpoint (GET) in the batched simulator, an expert,
a baseline."""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

import numpy as np
import torch

from lerobot_get.conventions import from_slots, slot_index
from lerobot_get.errors import ExpertError, LerobotGetError
from lerobot_get.policies.get.processor_get import schema_frame
from lerobot_get.sim.evaluate import BASELINES
from lerobot_get.sim.task import CubeRotation


class CheckpointPolicy:
    """Feeds the env's state in the demo schema to ``select_action``; each env keeps its own history."""

    def __init__(self, env: CubeRotation, path: str | Path):
        from lerobot_get.policies.get import GETPolicy

        try:
            with contextlib.redirect_stdout(sys.stderr):  # LeRobot prints where it loads from; stdout may be --json
                self.policy = GETPolicy.from_pretrained(str(path))
        except (OSError, ValueError, FileNotFoundError) as e:
            raise LerobotGetError(f"GET checkpoint {path} cannot be loaded: {str(e).splitlines()[0]}") from None
        self.policy.eval()
        self.env = env
        self.slots = slot_index(env.hand)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        env = self.env
        frame = schema_frame(env.hand, env.q, env.target, env.phase)
        with torch.inference_mode():
            action = self.policy.select_action(frame)
        return np.clip(from_slots(action.numpy(), self.slots), -1.0, 1.0)

    def reset(self, envs: np.ndarray) -> None:
        self.policy.reset_envs(envs)


def policy_factory(spec: str):
    """``zero`` | ``gait`` | ``expert:ID`` | an expert's ``policy.pt`` (or its folder) | ``get:CHECKPOINT``
    (a GETPolicy ``pretrained_model`` folder) -> a function env -> policy, as ``evaluate`` takes."""
    if spec in BASELINES:
        return BASELINES[spec]
    if spec.startswith("get:"):
        path = Path(spec.removeprefix("get:"))
        if not (path / "config.json").exists():
            raise LerobotGetError(f"--policy {spec!r}: {path} is not a LeRobot checkpoint folder (no config.json)")
        return lambda env: CheckpointPolicy(env, path)
    from lerobot_get.experts.policy import ExpertPolicy, resolve_expert

    try:
        path = resolve_expert(spec)
    except ExpertError as e:
        raise ExpertError(f"unknown --policy {spec!r}: {e} "
                          f"(use {', '.join(BASELINES)}, expert:ID or a checkpoint path)") from None
    return lambda env: ExpertPolicy.load(path, env.num_envs, env.hand)
