"""``--teleop.type=leap_hand_leader`` over two emulated Dynamixel hands: a real ``lerobot-record`` run."""

import math
import struct

import numpy as np
import pytest
from conftest import run_lerobot
from dynamixel_emulator import DynamixelEmulator

from lerobot_get.hands import get_hand
from lerobot_get.robots import LeapHand, LeapHandConfig
from lerobot_get.robots.config_leap_hand_leader import LeapHandLeaderConfig
from lerobot_get.robots.leap_hand_leader import LeapHandLeader

PRESENT = 132
TICKS_PER_RAD = 4096 / (2 * math.pi)


def _ids(hand_id):
    return [int(j) for j in get_hand(hand_id).joint_names]


@pytest.mark.slow
def test_lerobot_record_with_a_leader_hand_writes_a_dataset(tmp_path, monkeypatch):
    from lerobot.datasets import LeRobotDataset

    monkeypatch.setattr("builtins.input", lambda *args: "")  # Enter at each homing
    hand = get_hand("139")
    with DynamixelEmulator(_ids("139")) as follower, DynamixelEmulator(_ids("139")) as leader:
        robot = LeapHand(LeapHandConfig(port=follower.port, hand="139", id="f", calibration_dir=tmp_path / "f"))
        robot.connect()
        robot.disconnect()
        teleop = LeapHandLeader(LeapHandLeaderConfig(port=leader.port, hand="139", id="l",
                                                     calibration_dir=tmp_path / "l"))
        teleop.connect()
        struct.pack_into("<i", leader.motors[1].table, PRESENT, 2048 + round(0.6 * TICKS_PER_RAD))
        struct.pack_into("<i", leader.motors[2].table, PRESENT, 2048 + round(3.0 * TICKS_PER_RAD))  # past its limit
        assert teleop.get_action()["1.pos"] == pytest.approx(0.6, abs=2e-3)
        teleop.disconnect()

        root = tmp_path / "recorded"
        result = run_lerobot(
            "lerobot-record", "--robot.type=leap_hand", f"--robot.port={follower.port}", "--robot.hand=139",
            "--robot.id=f", f"--robot.calibration_dir={tmp_path / 'f'}", "--teleop.type=leap_hand_leader",
            f"--teleop.port={leader.port}", "--teleop.hand=139", "--teleop.id=l",
            f"--teleop.calibration_dir={tmp_path / 'l'}", "--dataset.repo_id=local/leader", f"--dataset.root={root}",
            "--dataset.single_task=rotate", "--dataset.fps=20", "--dataset.num_episodes=1",
            "--dataset.episode_time_s=1.5", "--dataset.reset_time_s=0", "--dataset.push_to_hub=false",
            "--play_sounds=false", cwd=tmp_path)
        assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    dataset = LeRobotDataset("local/leader", root=root)
    joints = [f"{j}.pos" for j in hand.joint_names]
    assert dataset.fps == 20 and dataset.num_frames >= 10 and dataset.features["action"]["names"] == joints
    frames = dataset.hf_dataset.with_format("numpy")
    action, state = np.stack(frames["action"]), np.stack(frames["observation.state"])
    j1, j2 = joints.index("1.pos"), joints.index("2.pos")
    assert np.allclose(action[:, j1], 0.6, atol=2e-3)  # the leader's angle is the follower's target
    # The follower moves towards it by at most max_relative_target (0.25 rad) a step, and stays in its limits.
    assert np.abs(np.diff(state[:, j1])).max() <= 0.25 + 2e-3 and state[-1, j1] == pytest.approx(0.6, abs=2e-3)
    assert np.all(state <= hand.upper + 2e-3) and np.all(state >= hand.lower - 2e-3)
    assert state[-1, j2] == pytest.approx(hand.upper[hand.joint_names.index("2")], abs=2e-3)
