"""GET's processors: LeRobot's standard steps (rename, batch, device, normaliser), so checkpoints load
and fine-tune like any policy's. GET-Zero normalises nothing (IDENTITY for state and action).

Two more steps let the same checkpoint drive a robot. ``lerobot-rollout`` hands a policy only the
robot's joint angles (and velocities, if it reads them) as one ``observation.state`` in the robot's
feature order, and maps the output back by the robot's joint names. For such a frame,
:class:`RobotObservationStep` builds the demo schema (16 slots, PD target, phase, mask, hand code)
and :class:`RobotActionStep` turns the policy's delta action into the hand's absolute targets with
the simulator's own :func:`~lerobot_get.sim.task.next_target`. Frames already in the schema
(datasets, the sim env) pass both unchanged. The hand comes from :func:`attach_hand` (a
``leap_hand`` robot calls it when it connects): a rollout names the hand once, on the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from lerobot.configs import PipelineFeatureType, PolicyFeature
from lerobot.processor import (
    ObservationProcessorStep,
    PolicyActionProcessorStep,
    ProcessorStepRegistry,
    make_default_policy_processor_steps,
    make_policy_processor_pipelines,
)

from lerobot_get.hands import HandError, hand_code
from lerobot_get.hands.spec import Hand
from lerobot_get.policies.get.configuration_get import GETConfig
from lerobot_get.sim.gym_env import SLOTS, slot_index
from lerobot_get.sim.task import TaskConfig, gait_phase, next_target


def schema_frame(hand: Hand, q: np.ndarray, target: np.ndarray, phase: np.ndarray) -> dict[str, torch.Tensor]:
    """A batch of frames in the demo schema from (B, joints) angles and PD targets and (B, 2) phase."""
    slots, b = slot_index(hand), len(q)

    def in_slots(values) -> torch.Tensor:
        out = np.zeros((b, SLOTS), dtype=np.float32)
        out[:, slots] = values
        return torch.from_numpy(out)

    return {"observation.state": in_slots(q), "observation.pd_target": in_slots(target),
            "observation.phase": torch.from_numpy(np.asarray(phase, dtype=np.float32)),
            "observation.joint_mask": in_slots(1.0),
            "observation.hand_index": torch.full((b, 1), float(hand_code(hand.id)))}


class HandSession:
    """One hand's control state between a robot observation and the action that answers it."""

    def __init__(self, hand: Hand):
        self.hand = hand
        self.slots = slot_index(hand)
        self.phase_period = TaskConfig().phase_period
        self.reset()

    def reset(self) -> None:
        self.steps = 0
        self.target: np.ndarray | None = None  # an episode starts with the PD target at the hand's pose
        self.awaiting_action = False

    def observe(self, state: torch.Tensor) -> dict[str, torch.Tensor]:
        q = state.detach().cpu().double().numpy().reshape(-1)
        n = len(self.slots)
        if q.size not in (n, 2 * n):  # angles, or angles then velocities (a leap_hand with read_velocity)
            raise HandError(f"observation.state has {q.size} values but hand {self.hand.id} has "
                            f"{n} joints ({', '.join(self.hand.joint_names)})")
        q = q[:n]
        if self.target is None:
            self.target = np.clip(q, self.hand.lower, self.hand.upper)
        phase = gait_phase(self.steps, self.phase_period)
        self.steps += 1
        self.awaiting_action = True
        return schema_frame(self.hand, q[None], self.target[None], phase)

    def act(self, action: torch.Tensor) -> torch.Tensor:
        """(1, 16) delta actions -> (1, joints) absolute targets (rad) in the hand's joint order."""
        delta = action.detach().cpu().double().numpy().reshape(-1, SLOTS)[-1, self.slots]
        self.target = next_target(self.target, delta, self.hand.lower, self.hand.upper)
        self.awaiting_action = False
        return torch.from_numpy(self.target.astype(np.float32))[None]


_session: HandSession | None = None


def attach_hand(hand: Hand) -> HandSession:
    """Make ``hand`` the one robot frames in this process belong to (a fresh episode)."""
    global _session
    _session = HandSession(hand)
    return _session


def detach_hand(hand: Hand) -> None:
    global _session
    if _session is not None and _session.hand.id == hand.id:
        _session = None


@ProcessorStepRegistry.register("get_robot_observation")
@dataclass
class RobotObservationStep(ObservationProcessorStep):
    """A robot's joint angles (no ``observation.pd_target``) -> the demo schema for the attached hand."""

    def observation(self, observation: dict) -> dict:
        if "observation.pd_target" in observation:
            return observation
        if _session is None:
            raise HandError("GET got a frame with observation.state but no observation.pd_target (a robot's "
                            "joint angles, or a dataset not in the lerobot_get demo schema) and no LEAP hand is "
                            "attached: drive a --robot.type=leap_hand, or call "
                            "lerobot_get.policies.get.processor_get.attach_hand(hand) first")
        return {**observation, **_session.observe(observation["observation.state"])}

    def reset(self) -> None:
        if _session is not None:
            _session.reset()

    def transform_features(self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]):
        return features


@ProcessorStepRegistry.register("get_robot_action")
@dataclass
class RobotActionStep(PolicyActionProcessorStep):
    """For an action answering a robot frame: delta action -> the hand's absolute joint targets."""

    def action(self, action: torch.Tensor) -> torch.Tensor:
        if _session is None or not _session.awaiting_action:
            return action
        return _session.act(action)

    def transform_features(self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]):
        return features


def make_get_pre_post_processors(config: GETConfig, dataset_stats: dict | None = None):
    s = make_default_policy_processor_steps(config, dataset_stats, normalizer_device=config.device)
    return make_policy_processor_pipelines(
        input_steps=[s.rename_observations, s.add_batch_dim, RobotObservationStep(), s.to_device, s.normalize],
        output_steps=[s.unnormalize, s.to_cpu, RobotActionStep()],
    )
