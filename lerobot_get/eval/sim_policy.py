"""The policies ``lerobot-get eval`` scores: a LeRobot checkpoint (GET) in the batched simulator, an expert,
a baseline."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from lerobot_get.conventions import from_slots, slot_index
from lerobot_get.errors import ExpertError, LerobotGetError
from lerobot_get.policies.get.processor_get import schema_frame
from lerobot_get.sim.evaluate import BASELINES, PerHand
from lerobot_get.sim.task import CubeRotation


class CheckpointPolicy:
    """A GET checkpoint acting for the envs of several hands (one task each) in one ``select_action`` call
    per control step: the hands' frames in the demo schema, stacked; each env keeps its own history."""

    def __init__(self, tasks: list[CubeRotation], path: str | Path):
        from lerobot_get.policies.hub import load_policy

        self.policy = load_policy(path)
        self.policy.eval()
        self.tasks = tasks
        self.slots = [slot_index(task.hand) for task in tasks]
        self.offsets = np.cumsum([0] + [task.num_envs for task in tasks])

    def __call__(self, observations: list[np.ndarray]) -> list[np.ndarray]:
        frames = [schema_frame(task.hand, task.q, task.target, task.phase) for task in self.tasks]
        batch = {k: torch.cat([f[k] for f in frames]) for k in frames[0]}
        with torch.inference_mode():
            action = self.policy.select_action(batch).numpy()
        return [np.clip(from_slots(action[a:b], slots), -1.0, 1.0)
                for a, b, slots in zip(self.offsets[:-1], self.offsets[1:], self.slots, strict=True)]

    def reset(self, hand_index: int, envs: np.ndarray) -> None:
        self.policy.reset_envs(self.offsets[hand_index] + np.asarray(envs))


def hands_policy_factory(spec: str):
    """Like :func:`policy_factory`, for :func:`~lerobot_get.sim.evaluate.evaluate_many`: a function
    tasks -> a policy of all their hands. ``get:CHECKPOINT`` acts for every hand in one call; ``expert:``
    (no id) is each hand's own shipped expert; the others are one policy per hand."""
    if spec.startswith("get:"):
        path = _checkpoint_folder(spec)
        return lambda tasks: CheckpointPolicy(tasks, path)
    if spec == "expert:":
        return lambda tasks: PerHand(tasks, lambda task: policy_factory(f"expert:{task.hand.id}")(task))
    factory = policy_factory(spec)
    return lambda tasks: PerHand(tasks, factory)


def _checkpoint_folder(spec: str) -> str:
    """``get:FOLDER`` or ``get:OWNER/NAME`` (a Hub repo id, from the local cache under HF_HUB_OFFLINE=1)."""
    from lerobot_get.paths import pretrained

    try:
        return pretrained(spec.removeprefix("get:"))
    except ValueError as e:
        raise LerobotGetError(f"--policy {spec!r}: {e}") from None


def policy_factory(spec: str):
    """``zero`` | ``gait`` | ``expert:ID`` | an expert's ``policy.pt`` (or its folder) | ``get:CHECKPOINT``
    (a GETPolicy ``pretrained_model`` folder) -> a function env -> policy, as ``evaluate`` takes."""
    if spec in BASELINES:
        return BASELINES[spec]
    if spec.startswith("get:"):
        path = _checkpoint_folder(spec)
        return lambda env: _OneHand(CheckpointPolicy([env], path))
    from lerobot_get.experts.policy import ExpertPolicy, resolve_expert

    try:
        path = resolve_expert(spec)
    except ExpertError as e:
        raise ExpertError(f"unknown --policy {spec!r}: {e} "
                          f"(use {', '.join(BASELINES)}, expert:ID or a checkpoint path)") from None
    return lambda env: ExpertPolicy.load(path, env.num_envs, env.hand)


class _OneHand:
    """A policy of several hands used for one: single arrays in and out (``policy_factory``'s shape)."""

    def __init__(self, policy: CheckpointPolicy):
        self.policy = policy

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.policy([obs])[0]

    def reset(self, envs: np.ndarray) -> None:
        self.policy.reset(0, envs)
