"""``lerobot-get demos import``: a dataset recorded on a LEAP hand (``--robot.type=leap_hand``) as a demo dataset.

A robot recording (``lerobot-record`` with a leader hand, ``lerobot-rollout --strategy.type=episodic``,
the real hand or its twin) has the robot's per-joint schema: ``observation.state`` names ``<joint>.pos``
(rad, then ``.vel`` / ``.current`` when read), ``action`` names ``<joint>.pos``, the absolute joint target
sent that frame (rad). GET trains on the demo schema (:mod:`lerobot_get.datasets.schema`): 16 motor-id
slots, a delta action, the PD target and the gait clock, and the hand in ``meta/embodiments.json``.

Per episode, frame ``t`` (``frame_index``):

- ``observation.state`` = the recorded ``<joint>.pos`` in their slots;
- ``observation.pd_target``: the target in force while that angle was read. It starts at the first
  angle and then moves as the simulator's does (:func:`~lerobot_get.conventions.next_target`), so the
  demos obey the same rule GET's actions are trained and run under;
- ``action`` = the delta that moves that target towards the recorded absolute target, ``(goal - target)
  * 24`` clipped to [-1, 1]. A recording that moves a joint faster than 1/24 rad a frame (a quick leader
  hand) saturates it: the share of saturated values is reported;
- ``observation.phase`` = the gait clock at ``frame_index`` (:func:`~lerobot_get.conventions.gait_phase`);
- ``observation.joint_mask``, ``observation.hand_index``: the hand's, given by ``--hand`` (a robot
  recording does not say which variant it was).

Cameras (``observation.images.*``, video or image) and other features of the recording are not carried (the
demo schema has none); the camera streams left behind are named in one line on stderr and in ``dropped_cameras``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from lerobot_get.conventions import (
    ACTION_SCALE,
    FPS,
    PHASE_PERIOD_S,
    gait_phase,
    next_target,
    slot_index,
    to_slots,
)
from lerobot_get.datasets.embodiments import read_info
from lerobot_get.errors import DemoError
from lerobot_get.hands import Hand, hand_code
from lerobot_get.paths import hub_snapshot


def robot_dataset_root(spec: str) -> Path:
    """A recorded dataset's folder: ``spec`` as a path on disk, else a Hub dataset repo id in the local cache.

    Args:
        spec: a folder, or ``owner/name``.

    Returns:
        The folder (on disk, or the cached snapshot).

    Raises:
        DemoError: neither a folder nor a cached Hub dataset (``hf download REPO --repo-type dataset`` fetches one).
    """
    path = Path(spec)
    if path.exists():
        return path
    parts = spec.split("/")
    snapshot = hub_snapshot(spec, "dataset") if len(parts) == 2 and all(parts) else None
    if snapshot is None:
        raise DemoError(f"{spec} is neither a dataset folder on disk nor a Hub dataset in the local cache "
                        f"(fetch it with: hf download {spec} --repo-type dataset)")
    return snapshot


def _robot_info(root: Path, hand: Hand) -> dict:
    """The recording's ``meta/info.json``, refused unless it is a robot recording of ``hand`` at 20 Hz."""
    path, info = root / "meta" / "info.json", read_info(root)
    features = info.get("features", {})
    if "observation.pd_target" in features:
        raise DemoError(f"{root} already has the demo schema (observation.pd_target): use it as it is")
    joints = [f"{j}.pos" for j in hand.joint_names]
    action = (features.get("action") or {}).get("names")
    state = (features.get("observation.state") or {}).get("names") or []
    if action is None or sorted(action) != sorted(joints):
        raise DemoError(f"{path}: action names {action} are not hand {hand.id}'s joints {joints} "
                        "(recorded on another variant? give its --hand)")
    if missing := [j for j in joints if j not in state]:
        raise DemoError(f"{path}: observation.state lacks {missing} of hand {hand.id} (has {state})")
    if info.get("fps") != FPS:
        raise DemoError(f"{path}: recorded at {info.get('fps')} fps, but GET's demos are {FPS} Hz (its action step "
                        f"and phase clock); record at 20 Hz (--dataset.fps=20)")
    return info


def robot_episodes(root: Path, hand: Hand) -> list[dict[str, np.ndarray]]:
    """Each episode of a robot recording as demo-schema arrays (see the module's docstring).

    Args:
        root: the recording's folder (a LeRobot v3 dataset of ``--robot.type=leap_hand``).
        hand: the variant it was recorded on.

    Returns:
        One dict per episode, in episode order: the schema's keys -> (frames, ...) float32 arrays.
    """
    from lerobot.datasets import LeRobotDataset

    info = _robot_info(root, hand)
    names = info["features"]
    joints = [f"{j}.pos" for j in hand.joint_names]
    state_columns = [names["observation.state"]["names"].index(j) for j in joints]
    action_columns = [names["action"]["names"].index(j) for j in joints]
    frames = LeRobotDataset(f"local/{root.name}", root=root).hf_dataset.with_format("numpy")
    episode = np.asarray(frames["episode_index"])
    frame_index = np.asarray(frames["frame_index"])
    state = np.stack(frames["observation.state"])[:, state_columns].astype(np.float64)
    goal = np.stack(frames["action"])[:, action_columns].astype(np.float64)
    if not (np.isfinite(state).all() and np.isfinite(goal).all()):
        raise DemoError(f"{root}: observation.state or action holds NaN or inf; nothing was imported")
    slots = slot_index(hand)
    out = []
    for e in np.unique(episode):
        rows = np.flatnonzero(episode == e)
        rows = rows[np.argsort(frame_index[rows])]
        if not np.array_equal(frame_index[rows], np.arange(len(rows))):
            raise DemoError(f"{root}: episode {int(e)} has frame indices that do not run 0..{len(rows) - 1}")
        target = np.clip(state[rows[0]], hand.lower, hand.upper)  # at the start the hand holds where it is
        targets, deltas = np.empty((len(rows), len(slots))), np.empty((len(rows), len(slots)))
        for t, row in enumerate(rows):
            targets[t] = target
            deltas[t] = np.clip((goal[row] - target) / ACTION_SCALE, -1.0, 1.0)
            target = next_target(target, deltas[t], hand.lower, hand.upper)
        n = len(rows)
        out.append({
            "observation.state": to_slots(state[rows], slots),
            "observation.pd_target": to_slots(targets, slots),
            "observation.phase": gait_phase(np.arange(n), PHASE_PERIOD_S).astype(np.float32),
            "observation.joint_mask": np.repeat(to_slots(np.ones(len(slots)), slots)[None], n, axis=0),
            "observation.hand_index": np.full((n, 1), hand_code(hand.id), dtype=np.float32),
            "action": to_slots(deltas, slots),
        })
    if not out:
        raise DemoError(f"{root} holds no frames")
    return out


def import_robot_dataset(source: str, hand: Hand, out: str | Path, repo_id: str | None = None) -> dict:
    """Convert a robot recording into a demo dataset at ``out`` (which must not exist), checked after.

    Args:
        source: the recording: a folder, or a Hub dataset repo id in the local cache.
        hand: the variant it was recorded on (``--hand``).
        out: the new demo dataset's folder.
        repo_id: its Hub name (default ``local/<out name>``).

    Returns:
        :func:`~lerobot_get.datasets.embodiments.demo_info` of the new dataset, plus ``source``,
        ``saturated``: the share of action values clipped to [-1, 1] (moves faster than 1/24 rad a frame),
        and ``dropped_cameras``: the recording's camera features, not carried.
    """
    from lerobot_get.datasets.collect import write_part
    from lerobot_get.datasets.embodiments import demo_info

    out = Path(out)
    if out.exists():
        raise DemoError(f"{out} exists; choose another --out")
    root = robot_dataset_root(source)
    episodes = robot_episodes(root, hand)
    write_part(out, repo_id or f"local/{out.name}", [hand] * len(episodes), episodes)
    values = np.concatenate([e["action"][:, slot_index(hand)] for e in episodes])
    cameras = camera_features(root)
    if cameras:
        print(f"lerobot-get: note: camera streams {', '.join(cameras)} of {root} are not carried (the demo schema "
              "has joints only)", file=sys.stderr)
    return demo_info(out) | {"source": str(root), "saturated": round(float(np.mean(np.abs(values) >= 1.0)), 4),
                             "dropped_cameras": cameras}


def camera_features(root: Path) -> list[str]:
    """The camera streams of a recording, which the demo schema does not carry.

    Args:
        root: the recorded LeRobot dataset's folder.

    Returns:
        Its features of dtype ``video`` or ``image``, in its ``meta/info.json`` order.
    """
    features = json.loads((root / "meta" / "info.json").read_text()).get("features", {})
    return [k for k, f in features.items() if f.get("dtype") in ("video", "image")]
