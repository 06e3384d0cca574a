"""``lerobot-get demos import``: a LEAP-hand recording (the robot's per-joint schema) becomes a demo dataset."""

import json
import math
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lerobot_get.conventions import FPS, slot_index
from lerobot_get.datasets.embodiments import check_dataset, read_embodiments
from lerobot_get.datasets.import_robot import import_robot_dataset
from lerobot_get.errors import DemoError
from lerobot_get.hands import get_hand, hand_code

TICKS_PER_RAD = 4096 / (2 * math.pi)


def _record(root: Path, hand_id: str, episodes: list[tuple[np.ndarray, np.ndarray]], fps: int = FPS,
            extra_state: bool = False) -> Path:
    """A dataset as ``lerobot-record`` writes one for ``--robot.type=leap_hand``: (state, action) per episode, rad."""
    from lerobot.datasets import LeRobotDataset

    joints = [f"{j}.pos" for j in get_hand(hand_id).joint_names]
    state_names = joints + ([f"{j}.vel" for j in get_hand(hand_id).joint_names] if extra_state else [])
    features = {"observation.state": {"dtype": "float32", "shape": (len(state_names),), "names": state_names},
                "action": {"dtype": "float32", "shape": (len(joints),), "names": joints}}
    dataset = LeRobotDataset.create(repo_id="local/recorded", fps=fps, features=features, root=root,
                                    robot_type="leap_hand", use_videos=False)
    for state, action in episodes:
        for q, a in zip(state, action, strict=True):
            q = np.concatenate([q, np.full_like(q, 0.5)]) if extra_state else q
            dataset.add_frame({"observation.state": q.astype(np.float32), "action": a.astype(np.float32),
                               "task": "rotate"})
        dataset.save_episode()
    dataset.finalize()
    return root


def test_a_recording_becomes_demos_whose_targets_follow_the_simulators_rule(tmp_path):
    hand = get_hand("139")
    n, j = len(hand.joint_names), hand.joint_names.index("1")
    state = np.zeros((12, n)) + 0.01 * np.arange(12)[:, None]
    state[:, j - 1] = hand.upper[j - 1] - 0.03  # joint 0 near its upper limit
    goal = state.copy()
    goal[:, j] = 0.3  # a leader jumping to 0.3 rad: 7.2 steps of 1/24 rad
    goal[6:, j - 1] = 5.0  # then past joint 0's upper limit
    second = (np.zeros((5, n)), np.zeros((5, n)) + 1e-3)
    source = _record(tmp_path / "recorded", "139", [(state, goal), second], extra_state=True)

    info = import_robot_dataset(str(source), hand, tmp_path / "demos")

    embodiments, lengths = check_dataset(tmp_path / "demos")
    assert lengths == [12, 5] and embodiments.episodes == ["139", "139"] and info["fps"] == FPS
    assert read_embodiments(tmp_path / "demos").hands["139"].to_dict() == hand.to_dict()
    from lerobot.datasets import LeRobotDataset

    frames = LeRobotDataset("local/demos", root=tmp_path / "demos").hf_dataset.with_format("numpy")
    episode = np.asarray(frames["episode_index"])
    get = {k: np.stack(frames[k])[episode == 0] for k in ("observation.state", "observation.pd_target", "action",
                                                         "observation.phase", "observation.joint_mask",
                                                         "observation.hand_index")}
    slots = slot_index(hand)
    s = slots[j]
    assert np.allclose(get["observation.state"][:, slots], state, atol=1e-6)
    assert np.all(get["observation.state"][:, [i for i in range(16) if i not in slots]] == 0)
    # The target starts at the first angle and climbs 1/24 rad a frame (action +1) until it holds 0.3 rad.
    target = get["observation.pd_target"][:, s]
    assert target[0] == 0.0 and np.allclose(np.diff(target[:8]), 1 / 24, atol=1e-6)
    assert np.allclose(get["action"][:7, s], 1.0) and 0 < get["action"][7, s] < 1 and target[8] == pytest.approx(0.3)
    assert np.allclose(get["action"][9:, s], 0.0, atol=1e-4)
    # Joint 0's goal past its limit: the target stops at the limit.
    assert np.allclose(get["observation.pd_target"][7:, slots[j - 1]], hand.upper[j - 1], atol=1e-6)
    assert np.all(get["observation.pd_target"][:, slots] <= hand.upper + 1e-6)
    # Each target is the simulator's next_target of the one before.
    delta = get["observation.pd_target"][1:] - get["observation.pd_target"][:-1]
    assert np.all(np.abs(delta) <= 1 / 24 + 1e-6)
    assert np.allclose(get["observation.phase"][0], [0, 1]) and get["observation.phase"][5, 0] == pytest.approx(
        math.sin(2 * math.pi * 5 * 0.05 / 2.0), abs=1e-6)
    assert np.all(get["observation.joint_mask"][:, slots] == 1) and get["observation.joint_mask"].sum(1).max() == n
    assert np.all(get["observation.hand_index"] == hand_code("139"))
    assert 0 < info["saturated"] < 0.2


def test_recordings_that_do_not_fit_are_refused_in_one_line(tmp_path):
    hand = get_hand("139")
    n = len(hand.joint_names)
    frames = [(np.zeros((3, n)), np.zeros((3, n)))]
    at_30 = _record(tmp_path / "at30", "139", frames, fps=30)
    with pytest.raises(DemoError, match=r"recorded at 30 fps, but GET's demos are 20 Hz .*--dataset.fps=20"):
        import_robot_dataset(str(at_30), hand, tmp_path / "a")
    ok = _record(tmp_path / "ok", "139", frames)
    with pytest.raises(DemoError, match=r"action names \['0.pos'.*\] are not hand 001's joints .*give its --hand"):
        import_robot_dataset(str(ok), get_hand("001"), tmp_path / "b")
    (tmp_path / "taken").mkdir()
    with pytest.raises(DemoError, match=r"taken exists; choose another --out"):
        import_robot_dataset(str(ok), hand, tmp_path / "taken")
    with pytest.raises(DemoError, match=r"someone/nothing is neither a dataset folder on disk nor a Hub dataset in "
                                        r"the local cache \(fetch it with: hf download someone/nothing --repo-type"):
        import_robot_dataset("someone/nothing", hand, tmp_path / "c")
    import_robot_dataset(str(ok), hand, tmp_path / "demos")
    with pytest.raises(DemoError, match=r"already has the demo schema"):
        import_robot_dataset(str(tmp_path / "demos"), hand, tmp_path / "d")
    assert not any((tmp_path / x).exists() for x in "abcd")


@pytest.mark.slow
def test_a_twin_recording_with_a_leader_trains_get(tmp_path, monkeypatch, cached_grasps):
    """``lerobot-record`` on the twin with an emulated leader -> ``lerobot-get demos import`` -> ``lerobot-train``."""
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parent.parent / "robots"))  # the emulator
    from conftest import run_lerobot
    from dynamixel_emulator import ADDR, DynamixelEmulator

    from lerobot_get.robots.config_leap_hand_leader import LeapHandLeaderConfig
    from lerobot_get.robots.leap_hand_leader import LeapHandLeader

    cached_grasps("139")
    monkeypatch.setattr("builtins.input", lambda *args: "")  # Enter at the leader's homing
    with DynamixelEmulator([int(j) for j in get_hand("001").joint_names]) as leader:
        teleop = LeapHandLeader(LeapHandLeaderConfig(port=leader.port, hand="001", id="l",
                                                     calibration_dir=tmp_path / "l"))
        teleop.connect()
        teleop.disconnect()
        struct.pack_into("<i", leader.motors[1].table, ADDR["present"], 2048 + round(0.6 * TICKS_PER_RAD))
        recorded = tmp_path / "recorded"
        result = run_lerobot(
            "lerobot-record", "--robot.type=leap_hand", "--robot.backend=sim", "--robot.hand=139",
            "--teleop.type=leap_hand_leader", f"--teleop.port={leader.port}", "--teleop.hand=001",
            "--teleop.follower_hand=139", "--teleop.id=l", f"--teleop.calibration_dir={tmp_path / 'l'}",
            "--dataset.repo_id=local/recorded", f"--dataset.root={recorded}", "--dataset.single_task=rotate",
            "--dataset.fps=20", "--dataset.num_episodes=1", "--dataset.episode_time_s=1.5",
            "--dataset.reset_time_s=0", "--dataset.push_to_hub=false", "--play_sounds=false", cwd=tmp_path)
        assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]

    demos = tmp_path / "demos"
    imported = subprocess.run([str(Path(sys.executable).parent / "lerobot-get"), "demos", "import", str(recorded),
                               "--hand", "139", "--out", str(demos), "--json"], capture_output=True, text=True,
                              timeout=300, check=False)
    assert imported.returncode == 0, imported.stderr[-3000:]
    info = json.loads(imported.stdout)
    assert info["hands"] == ["139"] and info["episodes"][0]["length"] >= 10 and info["saturated"] > 0

    out = tmp_path / "train"
    result = run_lerobot("lerobot-train", "--policy.type=get", "--policy.preset=small", "--dataset.repo_id=local/demos",
                         f"--dataset.root={demos}", "--policy.device=cpu", "--policy.push_to_hub=false",
                         "--wandb.enable=false", "--steps=2", "--batch_size=4", "--save_freq=2", "--num_workers=0",
                         "--log_freq=1", f"--output_dir={out}", cwd=tmp_path)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    assert (out / "checkpoints" / "000002" / "pretrained_model" / "model.safetensors").is_file()
