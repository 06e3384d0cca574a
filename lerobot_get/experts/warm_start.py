"""Warm starts: a new hand's expert begins from a shipped expert's actor, its weights mapped by motor id.

Every hand's joints are named by the real motor ids ("0".."15"), and an expert's observation and
action have one slot per present joint in motor-id order (observation frame: [q, target] per joint,
then the gait phase; ``TaskConfig.history`` frames). So the source actor's input columns and output
rows can be moved to the target hand's slots of the same motor: a joint both hands have keeps its
weights and normaliser statistics, a joint only the source has is dropped (as if its input sat at its
mean), and a joint only the target has starts with zero weights (invisible at first, still
learnable) and a unit normaliser. The critic and the action std start fresh: the shipped
``policy.pt`` holds only the deterministic actor.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from lerobot_get.errors import ExpertError
from lerobot_get.hands import get_hand
from lerobot_get.hands.family import hand_split, split_ids, split_set
from lerobot_get.hands.spec import Hand
from lerobot_get.paths import SHIPPED_EXPERTS

STEADY_SOURCE_DROPS_PER_MIN = 1.0  # in the source's own final score; the bar itself allows 2


def graph_distance(a: Hand, b: Hand) -> int:
    """How far apart two hands are as graphs.

    Args:
        a, b: the hands.

    Returns:
        The motors present in one hand only plus the links extended in one hand only.
    """
    extended = [{link.name for link in h.links if link.extended} for h in (a, b)]
    return len(set(a.joint_names) ^ set(b.joint_names)) + len(extended[0] ^ extended[1])


def stubs(hand: Hand) -> set[str]:
    """The fingers cut to one joint (MCP flexion driving the fingertip from the palm).

    Args:
        hand: the hand.

    Returns:
        Their names (``index``, ``middle``, ``ring``).
    """
    return {finger for finger, joints in hand.fingers.items() if joints == 1}


def training_hands() -> set[str]:
    """The hands whose experts may shape a teacher: the train split less the validation hands.

    Returns:
        Zero-padded ids (the ``paper`` split set's train hands, were every train hand to have an expert).
    """
    return set(split_set("paper", expert_hands=split_ids("train"))["train"])


def lineage(hand_id: str, root: Path = SHIPPED_EXPERTS) -> list[str]:
    """An expert and the experts it was warm-started from, as the manifests under ``root`` record them.

    Args:
        hand_id: the expert's hand.
        root: a folder of ``<hand>/manifest.json``; an ancestor without one there ends the chain (its id is
            still listed).

    Returns:
        ``[hand_id, source, source's source, ...]``; a run continued from its own hand adds nothing.
    """
    chain = [hand_id]
    while (manifest := Path(root) / chain[-1] / "manifest.json").exists():
        source = (json.loads(manifest.read_text()).get("warm_start") or {}).get("hand")
        if source is None or source in chain:
            break
        chain.append(source)
    return chain


def nearest_expert(hand: Hand, root: Path = SHIPPED_EXPERTS) -> tuple[Hand, Path]:
    """The shipped expert to start ``hand`` from, never ``hand``'s own: the same thumb (3 or 4 joints) if any
    has it, then the same fingers cut to a stub (one joint: the fingertip turns on the palm), then one whose
    own score drops the cube at most ``STEADY_SOURCE_DROPS_PER_MIN``, then one whose hand has every motor of
    ``hand`` (then no joint starts blind), the fewest graph differences, then the lowest id. A hand that may
    teach the zero-shot student (a train-split hand, or one in no split) starts only from experts whose whole
    warm-start lineage is training hands (:func:`lineage`; train split, not validation), so no held-out hand
    shapes a teacher.

    The thumb comes first because its grasp pose differs (``Hand.grasp_pose``): on hand 221 a 3-joint-thumb
    source's gait turned the cube at 7.9 deg/s before any training, its 4-joint twin's at 0.8. A stub is a
    finger of another shape, not a shorter one: hand 204 (index stub) turned the cube at 7.6 deg/s from 194
    (index stub, 1.37 drops/min) before any training, at 3.0 from the steadier 129 (whole index), and 129's
    runs ended at 9.5-10.1 after 11M steps. Steadiness next: on the short thumb's own grasp pose all three
    runs started from 119 (1.03 drops/min) learned to fling the cube (4.5-11.2 drops/min), none of the twelve
    from steadier short-thumb experts did (docs/experts.md).

    Args:
        hand: the hand to train.
        root: a folder of ``<hand>/manifest.json`` + ``policy.pt`` (default: the shipped experts).

    Returns:
        (source hand, its ``policy.pt``).

    Raises:
        ExpertError: no candidate under ``root``.
    """
    teacher, hand_stubs = hand_split(hand.id) in ("train", None), stubs(hand)
    allowed = training_hands() if teacher else None
    candidates = []
    for manifest in sorted(Path(root).glob("*/manifest.json")):
        source_id = manifest.parent.name
        if (source_id == hand.id or not manifest.with_name("policy.pt").exists()
                or (teacher and not set(lineage(source_id, root)) <= allowed)):
            continue
        source = get_hand(source_id)
        drops_per_min = json.loads(manifest.read_text())["score"]["drops_per_min"]
        rank = (source.has_short_thumb != hand.has_short_thumb, len(stubs(source) ^ hand_stubs),
                drops_per_min > STEADY_SOURCE_DROPS_PER_MIN,
                not set(hand.joint_names) <= set(source.joint_names), graph_distance(hand, source), source.id)
        candidates.append((rank, source, manifest.with_name("policy.pt")))
    if not candidates:
        raise ExpertError(f"no shipped expert under {root} to warm-start hand {hand.id} from"
                          + (" (a train hand or one in no split starts only from experts whose lineage is training "
                             "hands: train split, not validation)" if teacher else ""))
    _, source, policy = min(candidates, key=lambda c: c[0])
    return source, policy


def source_hand(policy: Path) -> Hand:
    """The hand an expert's ``policy.pt`` was trained on, from the ``manifest.json`` beside it.

    Args:
        policy: the ``policy.pt``.

    Returns:
        The :class:`Hand` its manifest names.

    Raises:
        ExpertError: no ``manifest.json`` beside it.
    """
    manifest = policy.with_name("manifest.json")
    if not manifest.exists():
        raise ExpertError(f"warm start {policy}: no manifest.json beside it to say which hand it was trained on")
    return get_hand(str(json.loads(manifest.read_text())["hand"]))


def observation_slots(source: Hand, target: Hand, history: int) -> list[int | None]:
    """For each target observation column, the source column of the same quantity, or None.

    Args:
        source: the hand the source actor was trained on.
        target: the hand the actor is for.
        history: control steps stacked in the observation (``TaskConfig.history``); each frame is
            [q (dof), target (dof), sin, cos].

    Returns:
        ``history * (2 * target.dof + 2)`` entries: a source column index, or None for a joint the
        source lacks (the phase columns always map).
    """
    index = {name: k for k, name in enumerate(source.joint_names)}
    src_frame = 2 * source.dof + 2
    slots: list[int | None] = []
    for h in range(history):
        frame = [index.get(name) for name in target.joint_names]
        joint = [None if k is None else h * src_frame + k for k in frame]
        target_cols = [None if k is None else h * src_frame + source.dof + k for k in frame]
        phase = [h * src_frame + 2 * source.dof, h * src_frame + 2 * source.dof + 1]
        slots += joint + target_cols + phase
    return slots


def mapped_actor_state(source_state: dict[str, torch.Tensor], target_state: dict[str, torch.Tensor],
                       source: Hand, target: Hand, history: int) -> dict[str, torch.Tensor]:
    """The target actor's state dict with the source actor's weights moved to the same motors' slots.

    Args:
        source_state: the source actor's (or its TorchScript export's) state dict: ``obs_normalizer.*``
            and ``mlp.<i>.weight``/``bias`` (first layer (hidden, source obs), last (source dof, hidden)).
        target_state: a freshly built target actor's state dict (same hidden sizes); its other entries
            (the action std) are kept.
        source, target: the two hands.
        history: control steps stacked in the observation.

    Returns:
        A new state dict for the target actor: hidden layers copied; the first layer's columns and the
        normaliser's statistics moved to the same motors' slots (zero weights and a unit normaliser for
        a motor the source lacks); the last layer's rows moved likewise (zero for such a motor).

    Raises:
        ExpertError: the two actors' layers or hidden sizes differ, or the source's input width is not
            its hand's.
    """
    state = {k: v.clone() for k, v in target_state.items()}
    layers = sorted({int(k.split(".")[1]) for k in source_state if k.startswith("mlp.")})
    target_layers = sorted({int(k.split(".")[1]) for k in target_state if k.startswith("mlp.")})
    if layers != target_layers:
        raise ExpertError(f"warm start: source actor layers {layers} differ from the target's {target_layers}")
    for k in layers[1:-1]:
        for part in ("weight", "bias"):
            name = f"mlp.{k}.{part}"
            if source_state[name].shape != state[name].shape:
                raise ExpertError(f"warm start: {name} is {tuple(source_state[name].shape)} in the source actor, "
                                  f"{tuple(state[name].shape)} in the target's (other hidden sizes)")
            state[name] = source_state[name].clone()

    obs = observation_slots(source, target, history)
    first, last = f"mlp.{layers[0]}", f"mlp.{layers[-1]}"
    if source_state[f"{first}.weight"].shape[1] != history * (2 * source.dof + 2):
        raise ExpertError(f"warm start: the source actor takes {source_state[f'{first}.weight'].shape[1]} inputs, "
                          f"not the {history * (2 * source.dof + 2)} of hand {source.id} with history {history}")
    if source_state[f"{first}.weight"].shape[0] != state[f"{first}.weight"].shape[0]:
        raise ExpertError("warm start: the source actor's hidden sizes differ from the target's")
    state[f"{first}.weight"] = torch.zeros_like(state[f"{first}.weight"])
    state[f"{first}.bias"] = source_state[f"{first}.bias"].clone()
    for name in ("_mean", "_var", "_std"):  # a joint the source lacks: a unit normaliser until PPO's updates move it
        fill = 0.0 if name == "_mean" else 1.0
        state[f"obs_normalizer.{name}"] = torch.full_like(state[f"obs_normalizer.{name}"], fill)
    for col, src in enumerate(obs):
        if src is None:
            continue
        state[f"{first}.weight"][:, col] = source_state[f"{first}.weight"][:, src]
        for name in ("_mean", "_var", "_std"):
            state[f"obs_normalizer.{name}"][0, col] = source_state[f"obs_normalizer.{name}"][0, src]
    state["obs_normalizer.count"] = source_state["obs_normalizer.count"].clone()

    index = {name: k for k, name in enumerate(source.joint_names)}
    state[f"{last}.weight"] = torch.zeros_like(state[f"{last}.weight"])
    state[f"{last}.bias"] = torch.zeros_like(state[f"{last}.bias"])
    for row, name in enumerate(target.joint_names):
        if name in index:
            state[f"{last}.weight"][row] = source_state[f"{last}.weight"][index[name]]
            state[f"{last}.bias"][row] = source_state[f"{last}.bias"][index[name]]
    return state


def warm_start_actor(actor: torch.nn.Module, policy: Path, source: Hand, target: Hand, history: int) -> None:
    """Load into ``actor`` (rsl-rl ``MLPModel``) the shipped expert ``policy`` of hand ``source``, mapped onto
    ``target``'s motors (:func:`mapped_actor_state`).

    Args:
        actor: the new run's actor, changed in place.
        policy: the source expert's ``policy.pt`` (TorchScript).
        source: the hand it was trained on.
        target: the hand ``actor`` is for.
        history: control steps stacked in the observation.

    Raises:
        ExpertError: ``policy`` cannot be loaded or does not map (see :func:`mapped_actor_state`).
    """
    try:
        exported = torch.jit.load(str(policy), map_location="cpu")
    except (RuntimeError, ValueError, OSError) as e:
        raise ExpertError(f"warm start {policy} cannot be loaded: {str(e).splitlines()[0]}") from None
    actor.load_state_dict(mapped_actor_state(exported.state_dict(), actor.state_dict(), source, target, history))
