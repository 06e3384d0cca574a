"""GET's processors: LeRobot's standard steps (rename, batch, device, normaliser), so checkpoints load
and fine-tune like any policy's. GET-Zero normalises nothing (IDENTITY for state and action).

Two more steps let the same checkpoint drive a robot. ``lerobot-rollout`` hands a policy only the
robot's joint angles (and velocities, if it reads them) as one ``observation.state`` in the robot's
feature order, and maps the output back by the robot's joint names. For such a frame,
:class:`RobotObservationStep` builds the demo schema (16 slots, PD target, phase, mask, hand code)
and :class:`RobotActionStep` turns the policy's delta action into the hand's absolute targets with
the simulator's own :func:`~lerobot_get.conventions.next_target`. Frames already in the schema
(datasets, the sim env) pass both unchanged. The hand comes from :func:`lerobot_get.session.attach_hand`
(a ``leap_hand`` robot calls it when it connects): a rollout names the hand once, on the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from lerobot.configs import PipelineFeatureType, PolicyFeature
from lerobot.processor import (
    NormalizerProcessorStep,
    ObservationProcessorStep,
    PolicyActionProcessorStep,
    ProcessorStepRegistry,
    make_default_policy_processor_steps,
    make_policy_processor_pipelines,
)

from lerobot_get.conventions import OBSERVATION_FEATURES, slot_index, to_slots
from lerobot_get.hands import HandError, hand_code
from lerobot_get.hands.spec import Hand
from lerobot_get.policies.get.configuration_get import GETConfig
from lerobot_get.session import current_session

# A code and a mask, not measurements: LeRobot types every observation.* vector as STATE, and a MEAN_STD
# mapping would turn hand 139's code into a z-score the policy can no longer look the hand up by.
NOT_NORMALISED = ("observation.hand_index", "observation.joint_mask")


def schema_frame(hand: Hand, q: np.ndarray, target: np.ndarray, phase: np.ndarray) -> dict[str, torch.Tensor]:
    """A batch of frames in the demo schema for one hand.

    Args:
        hand: the hand.
        q: (B, joints) joint angles, rad, in ``hand.joint_names`` order.
        target: (B, joints) PD targets, rad.
        phase: (B, 2) sin and cos of the 2 s clock.

    Returns:
        ``observation.state``, ``observation.pd_target``, ``observation.joint_mask`` (B, 16) in motor-id
        slots (0 where absent), ``observation.phase`` (B, 2) float32, ``observation.hand_index`` (B, 1).
    """
    slots, b = slot_index(hand), len(q)
    return {"observation.state": torch.from_numpy(to_slots(q, slots)),
            "observation.pd_target": torch.from_numpy(to_slots(target, slots)),
            "observation.phase": torch.from_numpy(np.asarray(phase, dtype=np.float32)),
            "observation.joint_mask": torch.from_numpy(to_slots(np.ones((b, len(slots))), slots)),
            "observation.hand_index": torch.full((b, 1), float(hand_code(hand.id)))}


@ProcessorStepRegistry.register("get_add_batch_dim")
@dataclass
class AddBatchDimensionStep(ObservationProcessorStep):
    """An unbatched frame of the demo schema gets its batch dimension: a value of exactly the feature's shape,
    (values,), becomes (1, values), for every schema key (LeRobot's own batching step covers
    ``observation.state`` and images only). A batch of hand codes without their trailing dimension, (B,),
    stays as it is."""

    def observation(self, observation: dict) -> dict:
        """Args: a frame or batch, ``{key: tensor}``. Returns: the same keys, unbatched ones (1, ...)."""
        return {k: v.unsqueeze(0) if isinstance(v, torch.Tensor) and tuple(v.shape) == OBSERVATION_FEATURES.get(k)
                else v for k, v in observation.items()}

    def transform_features(self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]):
        """Returns: ``features`` unchanged (the step keeps the schema's shapes)."""
        return features


@ProcessorStepRegistry.register("get_robot_observation")
@dataclass
class RobotObservationStep(ObservationProcessorStep):
    """A robot's joint angles (no ``observation.pd_target``) -> the demo schema for the attached hand."""

    def observation(self, observation: dict) -> dict:
        """A robot frame: ``observation.state`` the hand's joint angles (rad, its joint order), or the angles
        then their velocities (rad/s, dropped), batched or not (:meth:`lerobot_get.session.HandSession.observe`).

        Returns:
            The frame with the demo schema's keys (:func:`schema_frame`) for the attached hand; a frame
            already in the schema as it is.

        Raises:
            HandError: a robot frame and no hand attached.
        """
        if "observation.pd_target" in observation:
            return observation
        session = current_session()
        if session is None:
            raise HandError("GET got a frame with observation.state but no observation.pd_target (a robot's "
                            "joint angles, or a dataset not in the lerobot_get demo schema) and no LEAP hand is "
                            "attached: drive a --robot.type=leap_hand, or call "
                            "lerobot_get.session.attach_hand(hand) first")
        q, target, phase = session.observe(observation["observation.state"].detach().cpu().double().numpy())
        return {**observation, **schema_frame(session.hand, q[None], target[None], phase)}

    def reset(self) -> None:
        """A new episode: the attached hand's session restarts its PD targets and clock."""
        session = current_session()
        if session is not None:
            session.reset()

    def transform_features(self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]):
        """Returns: ``features`` unchanged (the step keeps the schema's shapes)."""
        return features


@ProcessorStepRegistry.register("get_robot_action")
@dataclass
class RobotActionStep(PolicyActionProcessorStep):
    """For an action answering a robot frame: delta action -> the hand's absolute joint targets."""

    def action(self, action: torch.Tensor) -> torch.Tensor:
        """Args: (1, 16) delta action per motor-id slot in [-1, 1]. Returns: (1, joints) absolute joint
        targets (rad, within the limits) for the robot frame it answers; with none pending, ``action``.
        Raises: ActionError on a NaN or inf action."""
        session = current_session()
        if session is None or not session.awaiting_action:
            return action
        target = session.act(action.detach().cpu().double().numpy())
        return torch.from_numpy(target.astype(np.float32))[None]

    def transform_features(self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]):
        """Returns: ``features`` unchanged (the step keeps the schema's shapes)."""
        return features


def make_get_pre_post_processors(config: GETConfig, dataset_stats: dict | None = None):
    """LeRobot's policy pipelines for GET; the normaliser leaves :data:`NOT_NORMALISED` untouched.

    Args:
        config: the policy's config (features, normalisation, device).
        dataset_stats: the dataset's statistics, or None.

    Returns:
        (preprocessor, postprocessor): rename, batch, :class:`AddBatchDimensionStep`,
        :class:`RobotObservationStep`, device, normaliser; unnormaliser, CPU, :class:`RobotActionStep`.
    """
    s = make_default_policy_processor_steps(config, dataset_stats, normalizer_device=config.device)
    features = {k: f for k, f in {**config.input_features, **config.output_features}.items() if k not in NOT_NORMALISED}
    normalize = NormalizerProcessorStep(features=features, norm_map=config.normalization_mapping, stats=dataset_stats,
                                        device=config.device)
    return make_policy_processor_pipelines(
        input_steps=[s.rename_observations, s.add_batch_dim, AddBatchDimensionStep(), RobotObservationStep(),
                     s.to_device, normalize],
        output_steps=[s.unnormalize, s.to_cpu, RobotActionStep()],
    )
