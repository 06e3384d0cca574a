"""The LEAP hand's Dynamixel bus over real Protocol 2.0 packets (a pty emulator, no hardware)."""

import json

import pytest
from dynamixel_emulator import DynamixelEmulator, crc16, packet

from lerobot_get.cli import main
from lerobot_get.hands import get_hand
from lerobot_get.robots.motors import (
    LEAP_MODEL_NUMBER,
    LeapMotorsBus,
    check_hand,
    hand_motors,
)


def _ids(hand_id):
    return [int(j) for j in get_hand(hand_id).joint_names]


def test_packets_have_dynamixel_crc_and_byte_stuffing():
    # e-Manual example: ping id 1 -> FF FF FD 00 01 03 00 01 19 4E
    assert packet(1, 0x01, b"") == bytes.fromhex("FFFFFD0001030001194E")
    assert crc16(bytes.fromhex("FFFFFD00010300 01".replace(" ", ""))) == 0x4E19
    assert b"\xff\xff\xfd\xfd" in packet(1, 0x03, b"\xff\xff\xfd")


def test_hand_check_reports_missing_unexpected_and_health(capsys):
    ids = [i for i in _ids("139") if i != 12] + [5]  # thumb base missing, middle-finger motor present
    with DynamixelEmulator(ids) as emu:
        emu.motors[5].table[146] = 47
        report = check_hand(emu.port, get_hand("139"))
        assert report["missing"] == [12] and report["unexpected"] == [5] and report["wrong_model"] == []
        by_id = {m["id"]: m for m in report["motors"]}
        assert by_id[0] == {"id": 0, "model_number": LEAP_MODEL_NUMBER, "expected": True, "voltage_v": 5.0,
                            "temperature_c": 31}
        assert by_id[5]["temperature_c"] == 47 and not by_id[5]["expected"]
        assert main(["hand", "check", "--port", emu.port, "--hand", "139", "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["missing"] == [12]
        assert main(["hand", "check", "--port", emu.port, "--hand", "139"]) == 0
        assert "missing [12], unexpected [5]" in capsys.readouterr().out
    assert main(["hand", "check", "--port", "/dev/does-not-exist", "--hand", "001"]) == 2
    assert "cannot open serial port /dev/does-not-exist" in capsys.readouterr().err


def test_bus_handshake_sync_read_write_and_faults():
    hand = get_hand("139")
    with DynamixelEmulator(_ids("139")) as emu:
        bus = LeapMotorsBus(emu.port, hand_motors(hand))
        bus.connect()  # pings every motor, checks model 1240
        assert bus.sync_read("Present_Position", normalize=False) == {j: 2048 for j in hand.joint_names}
        bus.sync_write("Torque_Enable", {j: 1 for j in hand.joint_names})
        bus.sync_write("Goal_Position", {"0": 1000, "15": 3000}, normalize=False)
        read = bus.sync_read("Present_Position", normalize=False)
        assert read["0"] == 1000 and read["15"] == 3000 and read["1"] == 2048
        sync_writes = [r for r in emu.received if r[1] == 0x83]
        assert sync_writes and sync_writes[-1][0] == 0xFE  # one broadcast packet for the whole hand
        emu.corrupt_replies = 1
        with pytest.raises(ConnectionError, match="Incorrect status packet"):
            bus.sync_read("Present_Position", normalize=False)
        emu.silent.add(9)
        with pytest.raises(ConnectionError, match="no status packet"):
            bus.sync_read("Present_Position", normalize=False)
        emu.silent.clear()
        bus.disconnect(disable_torque=True)
        assert all(m.table[64] == 0 for m in emu.motors.values())  # limp on disconnect


def test_a_missing_motor_is_named_at_connect():
    hand = get_hand("001")
    with DynamixelEmulator([i for i in _ids("001") if i != 7]) as emu:
        bus = LeapMotorsBus(emu.port, hand_motors(hand))
        with pytest.raises(RuntimeError, match=r"- 7 \(expected model: 1240\)"):
            bus.connect()


def test_the_bus_talks_at_the_hands_baud_rate_and_eeprom_needs_torque_off():
    hand = get_hand("139")
    with DynamixelEmulator(_ids("139")) as emu:  # motors at the LEAP's 4 Mbps
        slow = LeapMotorsBus(emu.port, hand_motors(hand), baudrate=1_000_000)
        with pytest.raises(RuntimeError, match=r"Missing motor IDs:\n  - 0 "):
            slow.connect()
        slow.port_handler.closePort()
        bus = LeapMotorsBus(emu.port, hand_motors(hand))
        bus.connect()
        bus.write("Torque_Enable", "1", 1)
        with pytest.raises(RuntimeError, match="not available to target address"):
            bus.write("Operating_Mode", "1", 5)  # EEPROM, torque on: refused as by a real motor
        bus.write("Torque_Enable", "1", 0)
        bus.write("Operating_Mode", "1", 5)
        assert emu.motors[1].table[11] == 5
        bus.disconnect(disable_torque=True)
