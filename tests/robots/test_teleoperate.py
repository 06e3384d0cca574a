"""Real ``lerobot-teleoperate`` (and ``lerobot-find-joint-limits``) with a leader hand over emulated Dynamixel hands."""

import math
import re
import struct

import pytest
from conftest import run_lerobot
from dynamixel_emulator import ADDR, SYNC_WRITE, DynamixelEmulator

from lerobot_get.hands import get_hand
from lerobot_get.robots import LeapHand, LeapHandConfig
from lerobot_get.robots.config_leap_hand_leader import LeapHandLeaderConfig
from lerobot_get.robots.control_rate import WINDOW
from lerobot_get.robots.leap_hand_leader import LeapHandLeader
from lerobot_get.robots.motors import to_rad

TICKS_PER_RAD = 4096 / (2 * math.pi)


def _ids(hand_id):
    return [int(j) for j in get_hand(hand_id).joint_names]


def _angle(emu, motor):
    return to_rad(struct.unpack_from("<i", emu.motors[motor].table, ADDR["present"])[0])


@pytest.mark.slow
def test_lerobot_teleoperate_drives_the_follower_from_a_larger_leader(tmp_path, monkeypatch):
    monkeypatch.setattr("builtins.input", lambda *args: "")  # Enter at each homing
    hand = get_hand("139")
    # The leader is a whole 001 hand; the follower (139) takes the joints it has, by motor id.
    with DynamixelEmulator(_ids("139")) as follower, DynamixelEmulator(_ids("001")) as leader:
        robot = LeapHand(LeapHandConfig(port=follower.port, hand="139", id="f", calibration_dir=tmp_path / "f"))
        robot.connect()
        robot.disconnect()
        teleop = LeapHandLeader(LeapHandLeaderConfig(port=leader.port, hand="001", follower_hand="139", id="l",
                                                     calibration_dir=tmp_path / "l"))
        teleop.connect()
        teleop.disconnect()
        struct.pack_into("<i", leader.motors[1].table, ADDR["present"], 2048 + round(0.6 * TICKS_PER_RAD))
        struct.pack_into("<i", leader.motors[2].table, ADDR["present"], 2048 + round(3.0 * TICKS_PER_RAD))  # too far
        struct.pack_into("<i", leader.motors[5].table, ADDR["present"], 2048 + round(0.9 * TICKS_PER_RAD))  # not in 139
        args = ["--robot.type=leap_hand", f"--robot.port={follower.port}", "--robot.hand=139", "--robot.id=f",
                f"--robot.calibration_dir={tmp_path / 'f'}", "--teleop.type=leap_hand_leader",
                f"--teleop.port={leader.port}", "--teleop.hand=001", "--teleop.follower_hand=139", "--teleop.id=l",
                f"--teleop.calibration_dir={tmp_path / 'l'}"]

        # LeRobot's default 60 fps: refused by the control-rate guard within its window, the hand left limp.
        start = {i: bytes(follower.motors[i].table[ADDR["present"]:ADDR["present"] + 4]) for i in _ids("139")}
        refused = run_lerobot("lerobot-teleoperate", *args, "--teleop_time_s=3", cwd=tmp_path)
        assert refused.returncode != 0
        rate = re.search(r"the control loop runs at ([\d.]+) Hz but this LEAP hand is set up for 20 Hz", refused.stderr)
        assert rate and float(rate.group(1)) > 25  # LeRobot's 60 fps, less what the bus transfers take
        goals = [p for _, instruction, p in follower.received if instruction == SYNC_WRITE
                 and struct.unpack_from("<H", p)[0] == ADDR["goal"]]
        assert 0 < len(goals) <= WINDOW and all(follower.motors[i].table[ADDR["torque"]] == 0 for i in _ids("139"))
        for i, ticks in start.items():  # the fingers put back by hand
            follower.motors[i].table[ADDR["present"]:ADDR["present"] + 4] = ticks
        assert abs(_angle(follower, 1)) < 2e-3

        result = run_lerobot("lerobot-teleoperate", *args, "--fps=20", "--teleop_time_s=1.5", cwd=tmp_path)
        assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
        # Joint 1 followed the leader's 0.6 rad (0.25 rad a step at most), joint 2 stopped at its upper limit.
        assert _angle(follower, 1) == pytest.approx(0.6, abs=2e-3)
        assert _angle(follower, 2) == pytest.approx(hand.upper[hand.joint_names.index("2")], abs=2e-3)
        assert all(follower.motors[i].table[ADDR["torque"]] == 0 for i in _ids("139"))  # limp after the run


@pytest.mark.slow
def test_lerobot_find_joint_limits_does_not_discover_plugins_in_lerobot_0_6_1(tmp_path):
    """LeRobot 0.6.1's ``lerobot-find-joint-limits`` never imports third-party plugins (no
    ``register_third_party_plugins``, no ``--*.discover_packages_path``), so no plugin robot parses. If this
    fails, LeRobot started discovering them there: run it on the emulator and update docs/real_hand.md."""
    result = run_lerobot("lerobot-find-joint-limits", "--robot.type=leap_hand", "--robot.port=/dev/null",
                         "--teleop.type=leap_hand_leader", "--teleop.port=/dev/null", "--urdf_path=hand.urdf",
                         cwd=tmp_path)
    assert result.returncode != 0 and "invalid choice: 'leap_hand'" in result.stderr
