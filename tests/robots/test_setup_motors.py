"""``lerobot-setup-motors`` for ``leap_hand`` and ``leap_hand_leader`` over emulated factory-fresh Dynamixel motors."""

import os
import re
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from dynamixel_emulator import DynamixelEmulator

from lerobot_get.errors import RobotError
from lerobot_get.hands import get_hand
from lerobot_get.robots import LeapHand, LeapHandConfig
from lerobot_get.robots.config_leap_hand_leader import LeapHandLeaderConfig
from lerobot_get.robots.leap_hand_leader import LeapHandLeader
from lerobot_get.robots.motors import check_hand

PROMPT = re.compile(r"Connect the controller board to motor (\d+) of .*press Enter\.\.\.$")


def _ids(hand_id):
    return [int(j) for j in get_hand(hand_id).joint_names]


def _setup_motors_cli(emu: DynamixelEmulator, *args: str) -> tuple[int, str, list[int]]:
    """Runs the real ``lerobot-setup-motors``; at each prompt only the motor it names is plugged in.

    Returns its exit code, its output and the motors in the order it asked for them.
    """
    command = [str(Path(sys.executable).parent / "lerobot-setup-motors"), *args]
    env = dict(os.environ, HF_HUB_OFFLINE="1", PYTHONWARNINGS="ignore", PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env)
    watchdog = threading.Timer(300, proc.kill)
    watchdog.start()
    output, pending, asked = "", "", []
    try:
        while char := proc.stdout.read(1):
            output, pending = output + char, pending + char
            prompt = PROMPT.search(pending)
            if prompt:  # the person plugs in that motor alone, then presses Enter
                asked.append(int(prompt.group(1)))
                emu.only_plugged(asked[-1])
                proc.stdin.write("\n")
                proc.stdin.flush()
                pending = ""
        return proc.wait(), output, asked
    finally:
        watchdog.cancel()


@pytest.mark.slow
def test_lerobot_setup_motors_numbers_factory_fresh_motors_of_the_robot(tmp_path):
    hand = get_hand("164")
    with DynamixelEmulator(_ids("164"), factory_fresh=True) as emu:  # every motor id 1 at 57600 bps
        assert check_hand(emu.port, hand)["missing"] == _ids("164")  # none answers at the hand's id and 4 Mbps
        rc, output, asked = _setup_motors_cli(
            emu, "--robot.type=leap_hand", f"--robot.port={emu.port}", "--robot.hand=164", "--robot.id=f",
            f"--robot.calibration_dir={tmp_path}")
        assert rc == 0, output[-3000:]
        assert asked == sorted(_ids("164"), reverse=True)  # every motor once, highest first
        emu.only_plugged()  # the hand assembled: every motor on one bus
        motors = emu.motors
        assert {place: (m.id, m.baudrate) for place, m in motors.items()} == {i: (i, 4_000_000) for i in _ids("164")}
        report = check_hand(emu.port, hand)
        assert report["missing"] == [] and report["unexpected"] == [] and report["wrong_model"] == []
    assert "leap_hand 164 motor 0: id 0 at 4000000 bps (was id 1 at 57600 bps)" in output


@pytest.mark.slow
def test_lerobot_setup_motors_sets_the_leaders_baud_rate(tmp_path):
    # A leader built from motors already numbered, at 1 Mbps; it is set to the 2 Mbps it is told.
    with DynamixelEmulator(_ids("200"), baudrate=1_000_000) as emu:
        rc, output, asked = _setup_motors_cli(
            emu, "--teleop.type=leap_hand_leader", f"--teleop.port={emu.port}", "--teleop.hand=200",
            "--teleop.baudrate=2000000", "--teleop.id=l", f"--teleop.calibration_dir={tmp_path}")
        assert rc == 0, output[-3000:]
        assert asked == sorted(_ids("200"), reverse=True)
        emu.only_plugged()
        assert {m.baudrate for m in emu.motors.values()} == {2_000_000}
        assert check_hand(emu.port, get_hand("200"), baudrate=2_000_000)["missing"] == []
    assert "leap_hand_leader 200 motor 4: id 4 at 2000000 bps (was id 4 at 1000000 bps)" in output


def test_two_motors_on_the_bus_are_refused_and_nothing_is_written(tmp_path, monkeypatch):
    with DynamixelEmulator([3, 9], baudrate=57600) as emu:
        robot = LeapHand(LeapHandConfig(port=emu.port, hand="001", calibration_dir=tmp_path, id="f"))
        monkeypatch.setattr("builtins.input", lambda *args: "")  # both motors stay plugged in
        with pytest.raises(RobotError, match=r"^leap_hand 001 motor 15: 2 motors answer at 57600 bps \(ids \[3, 9\]\); "
                                             r"plug in only the motor being set up"):
            robot.setup_motors()
        assert not robot.backend.bus.is_connected  # the port is closed again
        assert {place: (m.id, m.baudrate) for place, m in emu.motors.items()} == {3: (3, 57600), 9: (9, 57600)}


def test_another_model_on_the_bus_is_refused(tmp_path, monkeypatch):
    with DynamixelEmulator([1], model=1200) as emu:  # an XL330-M288 at 4 Mbps
        robot = LeapHand(LeapHandConfig(port=emu.port, hand="139", calibration_dir=tmp_path, id="f"))
        monkeypatch.setattr("builtins.input", lambda *args: "")
        with pytest.raises(RobotError, match=r"leap_hand 139 motor 15: the motor on the bus \(id 1 at 4000000 bps\) "
                                             r"is model 1200, not the LEAP hand's XC330-M288-T \(1240\)"):
            robot.setup_motors()
        assert emu.motors[1].id == 1


def test_the_twin_has_no_motors_to_set_up(capsys):
    LeapHand(LeapHandConfig(backend="sim", hand="139")).setup_motors()
    assert "no motors to set up" in capsys.readouterr().out


def test_a_leader_missing_follower_joints_is_refused_at_connect(tmp_path):
    with DynamixelEmulator(_ids("139")) as emu:
        leader = LeapHandLeader(LeapHandLeaderConfig(port=emu.port, hand="139", follower_hand="001", id="l",
                                                     calibration_dir=tmp_path))
        message = (r"leap_hand_leader: leader hand 139 has joints \['0', '1', '2', '3', '8', '9', '10', '11', '12', "
                   r"'13', '15'\] but follower hand 001 has \['0', '1', .*'15'\]: no leader joint for "
                   r"\['4', '5', '6', '7', '14'\]")
        with pytest.raises(RobotError, match=message) as refused:
            leader.connect()
        assert "\n" not in str(refused.value)
        assert not leader.is_connected and emu.received == []  # refused before a packet


def test_a_leader_with_more_joints_gives_the_followers_joints(tmp_path, monkeypatch):
    monkeypatch.setattr("builtins.input", lambda *args: "")  # Enter at homing
    with DynamixelEmulator(_ids("001")) as emu:
        leader = LeapHandLeader(LeapHandLeaderConfig(port=emu.port, hand="001", follower_hand="139", id="l",
                                                     calibration_dir=tmp_path))
        leader.connect()
        try:
            action = leader.get_action()
        finally:
            leader.disconnect()
    follower = [f"{j}.pos" for j in get_hand("139").joint_names]
    assert list(action) == follower == list(leader.action_features)
