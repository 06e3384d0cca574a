"""LeapHand (--robot.type=leap_hand) on an emulated Dynamixel hand, and its sim twin."""

import json
import math
import struct
import subprocess
import sys
from contextlib import closing

import numpy as np
import pytest
import torch
from conftest import run_lerobot
from dynamixel_emulator import DynamixelEmulator

from lerobot_get.conventions import slot_index
from lerobot_get.hands import HandError, get_hand
from lerobot_get.hands.urdf import urdf_text
from lerobot_get.policies.get import make_get_pre_post_processors
from lerobot_get.policies.get.configuration_get import demo_schema_config
from lerobot_get.robots import LeapHand, LeapHandConfig
from lerobot_get.robots.motors import HandSafetyError, to_rad, to_ticks
from lerobot_get.session import attach_hand, detach_hand


def _ids(hand_id):
    return [int(j) for j in get_hand(hand_id).joint_names]


@pytest.fixture
def no_prompt(monkeypatch):
    monkeypatch.setattr("builtins.input", lambda *args: "")  # the user pressing Enter at calibration


def _robot(emu, tmp_path, hand="139", **kw):
    return LeapHand(LeapHandConfig(port=emu.port, hand=hand, calibration_dir=tmp_path, **({"id": "test"} | kw)))


def test_angle_convention():
    assert to_ticks(0.0) == 2048 and to_ticks(-math.pi) == 0 and abs(to_rad(to_ticks(0.7)) - 0.7) < 2e-3


def test_control_loop_on_a_variant_hand(tmp_path, no_prompt):
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path)
        assert set(robot.action_features) == {f"{j}.pos" for j in get_hand("139").joint_names}
        robot.connect()
        assert robot.calibration_fpath.exists() and robot.is_connected
        modes = {m.table[11] for m in emu.motors.values()}
        assert modes == {5} and {m.table[64] for m in emu.motors.values()} == {1}  # current-based position, torque on
        assert int.from_bytes(emu.motors[0].table[84:86], "little") == 450  # side joint: 0.75 x P 600
        assert int.from_bytes(emu.motors[1].table[84:86], "little") == 600
        hand = get_hand("139")
        for _ in range(3):
            sent = robot.send_action({f"{j}.pos": 0.5 for j in hand.joint_names})
        obs = robot.get_observation()
        assert all(abs(obs[k] - sent[k]) < 2e-3 for k in obs)  # the ideal motors reached the sent targets
        assert abs(sent["1.pos"] - 0.5) < 1e-9  # after 3 steps of <= 0.25 rad
        sent = robot.send_action({f"{j}.pos": 10.0 for j in hand.joint_names})  # beyond every limit
        assert all(sent[f"{j}.pos"] <= u + 1e-9 for j, u in zip(hand.joint_names, hand.upper, strict=True))
        robot.disconnect()
        assert {m.table[64] for m in emu.motors.values()} == {0}


def test_velocity_and_current_on_request(tmp_path, no_prompt):
    joints = get_hand("139").joint_names
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path, read_velocity=True, read_current=True)
        robot.connect()
        struct.pack_into("<i", emu.motors[2].table, 128, -100)  # Present_Velocity: -100 x 0.229 rev/min
        struct.pack_into("<h", emu.motors[2].table, 126, -120)  # Present_Current: -120 mA
        obs = robot.get_observation()
        assert list(obs) == list(robot.observation_features)
        assert list(obs)[:len(joints)] == [f"{j}.pos" for j in joints]
        assert obs["2.vel"] == pytest.approx(-100 * 0.229 * 2 * math.pi / 60) and obs["3.vel"] == 0.0
        assert obs["2.current"] == -120.0 and obs["13.current"] == 0.0
        robot.disconnect()
    with pytest.raises(ValueError, match="read_current needs the real hand"):
        LeapHandConfig(backend="sim", hand="139", read_current=True)


def test_bad_targets_never_reach_the_bus(tmp_path, no_prompt):
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path, max_relative_target=None)
        robot.connect()
        before = len(emu.received)
        action = {f"{j}.pos": 0.1 for j in get_hand("139").joint_names}
        with pytest.raises(ValueError, match="target for joint 3 is nan; nothing was sent"):
            robot.send_action(action | {"3.pos": float("nan")})
        with pytest.raises(ValueError, match=r"missing \['9.pos'\]"):
            robot.send_action({k: v for k, v in action.items() if k != "9.pos"})
        with pytest.raises(ValueError, match=r"unknown \['5.pos'\]"):
            robot.send_action(action | {"5.pos": 0.0})
        assert len(emu.received) == before
        robot.disconnect()


def test_over_temperature_goes_limp_and_closes_the_port(tmp_path, no_prompt):
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path)
        robot.connect()
        emu.motors[13].table[146] = 80
        with pytest.raises(HandSafetyError, match=r"over 65 C: \{'13': 80\}"):
            robot.get_observation()
        assert not robot.is_connected and {m.table[64] for m in emu.motors.values()} == {0}


def test_a_lost_packet_streak_stops_the_hand(tmp_path, no_prompt):
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path)
        robot.connect()
        emu.corrupt_replies = 100
        with pytest.raises(ConnectionError, match="after 3 tries"):
            robot.get_observation()
        assert not robot.is_connected and {m.table[64] for m in emu.motors.values()} == {0}  # every motor limp
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path)
        robot.connect()
        emu.silent.add(3)  # a motor stops answering mid-run (a cable): it still hears the broadcast torque-off
        with pytest.raises(ConnectionError):
            robot.get_observation()
        assert not robot.is_connected and {m.table[64] for m in emu.motors.values()} == {0}


def _written_ids(received) -> set[int]:
    """Motor ids that got a write, or a slot in a sync write."""
    ids = set()
    for motor_id, instruction, params in received:
        if instruction == 0x03:
            ids.add(motor_id)
        elif instruction == 0x83:
            ids |= set(params[4::int.from_bytes(params[2:4], "little") + 1])
    return ids


def test_a_motor_the_variant_lacks_is_reported_and_left_alone(tmp_path, no_prompt, caplog):
    with DynamixelEmulator(_ids("139") + [5]) as emu:  # 139 has no middle finger, but motor 5 is still wired
        robot = _robot(emu, tmp_path)
        robot.connect()
        robot.send_action(robot.get_observation())
        robot.disconnect()
        assert robot.backend.unexpected_motors == [5]
        assert "motor id(s) [5] answer but the hand has no such joint" in caplog.text
        touched = _written_ids(emu.received)
        assert 5 not in touched and 12 in touched


def test_missing_motor_and_stored_calibration(tmp_path, no_prompt):
    with DynamixelEmulator([i for i in _ids("139") if i != 12]) as emu:
        with pytest.raises(RuntimeError, match=r"- 12 \(expected model: 1240\)"):
            _robot(emu, tmp_path).connect()
    with DynamixelEmulator(_ids("139")) as emu:
        first = _robot(emu, tmp_path)
        first.connect()
        first.disconnect()
    with DynamixelEmulator(_ids("139")) as emu:
        again = _robot(emu, tmp_path)  # loads test.json from the calibration dir, writes it to the motors
        assert again.calibration
        again.connect(calibrate=False)
        homing_writes = [r for r in emu.received if r[1] in (0x03, 0x83) and int.from_bytes(r[2][:2], "little") == 20]
        assert homing_writes
        again.disconnect()


def test_sim_twin_has_the_same_interface(cached_grasps):
    cached_grasps("139")
    robot = LeapHand(LeapHandConfig(backend="sim", hand="139"))
    robot.connect()
    assert robot.backend.twin.cube_scale[0] == 1.0  # the real cube's size, not the grasp cache's first bucket (0.9)
    obs = robot.get_observation()
    assert set(obs) == set(robot.observation_features)
    start = obs["1.pos"]
    sent = robot.send_action(obs | {"1.pos": start + 0.5})
    assert abs(sent["1.pos"] - (start + 1 / 24)) < 1e-6  # the twin moves targets at the policy's rate
    with pytest.raises(ValueError, match="nothing was sent"):
        robot.send_action(obs | {"1.pos": float("inf")})
    robot.disconnect()
    assert not robot.is_connected


def test_ctrl_c_mid_read_leaves_the_hand_limp(tmp_path, no_prompt, monkeypatch):
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path)
        robot.connect()

        def interrupted(*args, **kwargs):
            raise KeyboardInterrupt  # the user's Ctrl-C arriving during a bus read

        monkeypatch.setattr(robot.backend.bus, "sync_read", interrupted)
        with pytest.raises(KeyboardInterrupt):
            robot.get_observation()
        assert not robot.is_connected and {m.table[64] for m in emu.motors.values()} == {0}


@pytest.mark.slow
def test_lerobot_calibrate_homes_every_motor_to_the_open_pose(tmp_path):
    with DynamixelEmulator(_ids("139")) as emu:
        raw = {i: 1000 + 150 * k for k, i in enumerate(_ids("139"))}  # wherever the horns happen to sit
        for i, ticks in raw.items():
            struct.pack_into("<i", emu.motors[i].table, 132, ticks)
        result = run_lerobot("lerobot-calibrate", "--robot.type=leap_hand", f"--robot.port={emu.port}",
                             "--robot.hand=139", "--robot.id=mine", f"--robot.calibration_dir={tmp_path}", input="\n")
        assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
        stored = json.loads((tmp_path / "mine.json").read_text())
        assert {int(j): c["homing_offset"] for j, c in stored.items()} == {i: 2047 - t for i, t in raw.items()}
        robot = _robot(emu, tmp_path, id="mine")
        robot.connect()  # loads mine.json, asks nothing
        assert all(abs(q) < 2e-3 for q in robot.get_observation().values())  # the open pose reads 0 rad
        robot.disconnect()
        struct.pack_into("<i", emu.motors[12].table, 20, 0)
        struct.pack_into("<i", emu.motors[12].table, 132, 1500)
        emu.deaf.add(12)  # acknowledges every write, keeps its table: its homing never takes
        result = run_lerobot("lerobot-calibrate", "--robot.type=leap_hand", f"--robot.port={emu.port}",
                             "--robot.hand=139", "--robot.id=again", f"--robot.calibration_dir={tmp_path}", input="\n")
        assert result.returncode != 0 and "do not read the open pose (0 rad): {'12': -0.84" in result.stderr
        assert not (tmp_path / "again.json").exists()


def test_a_robot_frame_becomes_exactly_what_the_sim_env_shows(cached_grasps):
    """The GET processors turn a robot's joint angles into the env's schema and delta actions into the env's targets."""
    from lerobot_get.sim.gym_env import LeapCubeRotateEnv

    cached_grasps("139")
    hand = get_hand("139")
    with closing(LeapCubeRotateEnv(hand="139", randomize=False)) as env:
        obs, _ = env.reset(seed=0)
        pre, post = make_get_pre_post_processors(demo_schema_config("small"))
        slots, rng = slot_index(hand), np.random.default_rng(0)
        attach_hand(hand)
        pre.reset()
        for _ in range(5):
            frame = pre({"observation.state": torch.from_numpy(obs["agent_pos"][slots])[None]})
            for key, value in obs.items():
                name = "observation.state" if key == "agent_pos" else f"observation.{key}"
                np.testing.assert_allclose(frame[name][0].numpy(), value, atol=1e-6, err_msg=name)
            delta = rng.uniform(-1.5, 1.5, 16).astype(np.float32)  # beyond [-1, 1] too: both clip the same way
            target = post(torch.from_numpy(delta)[None])
            obs, *_ = env.step(delta)
            assert target.shape == (1, len(slots))
            np.testing.assert_allclose(target[0].numpy(), obs["pd_target"][slots], atol=1e-6)
    schema_frame = {k: v for k, v in frame.items() if k.startswith("observation.")}
    again = pre(schema_frame)  # a frame already in the schema (a dataset's, the env's) passes unchanged
    assert all(torch.equal(again[k], v) for k, v in schema_frame.items())
    with_velocity = pre({"observation.state": torch.cat([torch.ones(1, 11), torch.full((1, 11), 9.0)], dim=1)})
    assert with_velocity["observation.state"][0, slots].tolist() == [1.0] * 11  # angles first, velocities ignored
    with pytest.raises(HandError, match="observation.state has 16 values but hand 139 has 11 joints"):
        pre({"observation.state": torch.zeros(1, 16)})
    detach_hand(hand)
    with pytest.raises(HandError, match="no LEAP hand is attached"):
        pre({"observation.state": torch.zeros(1, 11)})


@pytest.mark.slow
def test_lerobot_rollout_records_a_get_checkpoint_on_the_sim_twin(trained_get, cached_grasps, tmp_path):
    """GET trained on hands 001 and 009 drives hand 139 (never seen) through the real ``lerobot-rollout``."""
    from lerobot.datasets import LeRobotDataset

    cached_grasps("139")
    hand = get_hand("139")
    root = tmp_path / "rollout_139"
    result = run_lerobot("lerobot-rollout", "--robot.type=leap_hand", "--robot.backend=sim", "--robot.hand=139",
                         f"--policy.path={trained_get}", "--fps=20", "--device=cpu", "--strategy.type=episodic",
                         "--dataset.repo_id=local/rollout_139", f"--dataset.root={root}",
                         "--dataset.single_task=rotate", "--dataset.fps=20",
                         "--dataset.num_episodes=2", "--dataset.episode_time_s=1.5", "--dataset.reset_time_s=0.5",
                         "--dataset.push_to_hub=false", "--play_sounds=false", "--return_to_initial_position=false",
                         cwd=tmp_path)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    dataset = LeRobotDataset("local/rollout_139", root=root)
    joints = [f"{j}.pos" for j in hand.joint_names]
    assert dataset.features["action"]["names"] == joints and dataset.features["observation.state"]["names"] == joints
    assert dataset.num_episodes == 2 and dataset.num_frames >= 10 and dataset.fps == 20
    frames = dataset.hf_dataset.with_format("numpy")
    action, state, episode = (np.stack(frames[k]) for k in ("action", "observation.state", "episode_index"))
    assert np.all(action >= hand.lower - 1e-6) and np.all(action <= hand.upper + 1e-6)
    for e in (0, 1):
        a, q = action[episode.ravel() == e], state[episode.ravel() == e]
        # Each episode starts with the PD target at the hand's pose and moves it by at most 1/24 rad a step.
        assert np.abs(a[0] - np.clip(q[0], hand.lower, hand.upper)).max() <= 1 / 24 + 1e-5
        assert np.abs(np.diff(a, axis=0)).max() <= 1 / 24 + 1e-5
        assert np.abs(np.diff(a, axis=0)).max() > 1e-4  # and the policy does move it


def test_health_checks_catch_heat_at_once_and_a_stall_over_three_checks(tmp_path, no_prompt):
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path, health_every=1)
        robot.connect()
        emu.motors[9].table[146] = 70
        with pytest.raises(HandSafetyError, match=r"over 65 C: \{'9': 70\}"):
            robot.get_observation()  # the very first step is checked
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path, health_every=1)
        robot.connect()
        struct.pack_into("<h", emu.motors[2].table, 126, 345)  # held at the 350 mA cap
        robot.get_observation()
        robot.get_observation()
        with pytest.raises(HandSafetyError, match=r"for 3 health checks in a row \(stalled\): \{'2': 345\}"):
            robot.get_observation()
        assert {m.table[64] for m in emu.motors.values()} == {0}
    with pytest.raises(ValueError, match="health_every must be >= 1"):
        LeapHandConfig(port="/dev/null", health_every=0)
    with pytest.raises(ValueError, match="over_current_ma 600 is above robot.current_limit_ma 350"):
        LeapHandConfig(port="/dev/null", over_current_ma=600)


def test_calibration_prompt_comes_with_torque_off(tmp_path, monkeypatch):
    with DynamixelEmulator(_ids("139")) as emu:
        torque_at_prompt = []
        monkeypatch.setattr("builtins.input",
                            lambda *a: torque_at_prompt.append({m.table[64] for m in emu.motors.values()}))
        robot = _robot(emu, tmp_path)
        robot.connect(calibrate=False)  # what lerobot-calibrate does first: the motors are configured, torque on
        assert {m.table[64] for m in emu.motors.values()} == {1} and not torque_at_prompt
        robot.calibrate()
        assert torque_at_prompt == [{0}]  # the person moving the fingers fights no motor
        assert {m.table[64] for m in emu.motors.values()} == {1}
        robot.disconnect()


def test_a_target_from_beyond_a_limit_stays_inside_it(tmp_path, no_prompt):
    hand = get_hand("139")
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path)
        robot.connect()
        upper = dict(zip(hand.joint_names, hand.upper, strict=True))["2"]
        struct.pack_into("<i", emu.motors[2].table, 132, to_ticks(upper + 0.6))  # pushed far past its limit
        sent = robot.send_action({f"{j}.pos": 0.0 for j in hand.joint_names} | {"2.pos": upper})
        assert sent["2.pos"] == pytest.approx(upper)
        assert struct.unpack_from("<i", emu.motors[2].table, 116)[0] == to_ticks(upper)
        robot.disconnect()


def test_a_process_that_ends_while_connected_leaves_the_hand_limp(tmp_path):
    script = ("from lerobot_get.robots import LeapHand, LeapHandConfig\n"
              "import pathlib, sys\n"
              "robot = LeapHand(LeapHandConfig(port=sys.argv[1], hand='139', id='x', "
              "calibration_dir=pathlib.Path(sys.argv[2])))\n"
              "robot.connect()\n"
              "raise SystemExit('a caller failed after connect, never calling disconnect')\n")
    with DynamixelEmulator(_ids("139")) as emu:
        result = subprocess.run([sys.executable, "-c", script, emu.port, str(tmp_path)], input="\n",
                                capture_output=True, text=True, timeout=300, check=False)
        assert result.returncode == 1 and "never calling disconnect" in result.stderr
        assert {m.table[64] for m in emu.motors.values()} == {0}


def _goal_writes(received) -> list[int]:
    """Every Goal_Position (address 116) value the motors were sent, by write or sync write."""
    goals = []
    for _, instruction, params in received:
        address = int.from_bytes(params[:2], "little")
        if instruction == 0x83 and address == 116:
            length = int.from_bytes(params[2:4], "little")
            goals += [struct.unpack_from("<i", params, k + 1)[0] for k in range(4, len(params), length + 1)]
        elif instruction == 0x03 and address == 116:
            goals.append(struct.unpack_from("<i", params, 2)[0])
    return goals


WORST_TARGETS = [-100.0, 1e9, -1e9, 3.14, -3.14, 7.0, -7.0, 0.0, 1e-300, -math.pi, math.pi]


@pytest.mark.parametrize("max_relative_target", [None, 0.25])
def test_no_goal_ever_leaves_the_safe_tick_range(tmp_path, no_prompt, user_home, max_relative_target):
    """The widest hand `hand add` accepts (limits just inside one turn) under the worst target sequence."""
    from lerobot_get.hands.user import add_user_hand
    from lerobot_get.robots.motors import SAFE_TICKS

    widest = urdf_text(get_hand("001"))
    for lower, upper in {(f'lower="{j.lower}"', f'upper="{j.upper}"') for j in get_hand("001").joints}:
        widest = widest.replace(lower, 'lower="-3.1415"').replace(upper, 'upper="3.1415"')
    path = tmp_path / "widest.urdf"
    path.write_text(widest)
    hand, _ = add_user_hand(path)
    assert set(hand.lower) == {-3.1415} and set(hand.upper) == {3.1415}
    with DynamixelEmulator(_ids("001")) as emu:
        robot = _robot(emu, tmp_path, hand="widest", max_relative_target=max_relative_target)
        robot.connect()
        for step in range(40):
            value = WORST_TARGETS[step % len(WORST_TARGETS)]
            if step % 7 == 3:  # a motor pushed (or wound) many turns away by hand between steps
                struct.pack_into("<i", emu.motors[2].table, 132, -63142 if step % 2 else 70000)
            robot.send_action({f"{j}.pos": value * (-1) ** int(j) for j in hand.joint_names})
        robot.disconnect()
        goals = _goal_writes(emu.received)
    assert len(goals) == 40 * 16
    assert SAFE_TICKS == (0, 4095) and all(SAFE_TICKS[0] <= g <= SAFE_TICKS[1] for g in goals), \
        (min(goals), max(goals))


def test_a_description_past_one_turn_is_still_clamped_on_the_bus(tmp_path, no_prompt, monkeypatch):
    """Defence in depth: a Hand that skipped validation (limits -inf, 1e9) still never gets a goal outside one turn."""
    import dataclasses

    from lerobot_get.robots.motors import SAFE_TICKS

    base = get_hand("139")
    unchecked = dataclasses.replace(base, joints=tuple(dataclasses.replace(j, lower=-math.inf, upper=1e9)
                                                       for j in base.joints))
    monkeypatch.setattr("lerobot_get.robots.leap_hand.get_hand", lambda _: unchecked)
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path, max_relative_target=None)
        robot.connect()
        sent = robot.send_action({f"{j}.pos": -100.0 for j in base.joint_names})
        assert sent["2.pos"] == pytest.approx(-math.pi)
        robot.send_action({f"{j}.pos": 1e9 for j in base.joint_names})
        robot.disconnect()
        goals = _goal_writes(emu.received)
    assert goals and min(goals) == SAFE_TICKS[0] and max(goals) == SAFE_TICKS[1]


def test_twin_and_real_hand_use_the_same_limits(tmp_path, user_home):
    """The MuJoCo twin's joint and actuator ranges are the limits the real hand clamps to."""
    import mujoco

    from lerobot_get.hands.mjcf import build_spec
    from lerobot_get.hands.user import add_user_hand

    path = tmp_path / "narrow.urdf"
    path.write_text(urdf_text(get_hand("001")).replace('lower="-0.506"', 'lower="-3.0"', 1))
    hand, _ = add_user_hand(path)
    robot = LeapHand(LeapHandConfig(port="/dev/null", hand="narrow", calibration_dir=tmp_path, id="t"))
    model = build_spec(hand).compile()
    for j in hand.joint_names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, j)
        assert tuple(model.jnt_range[jid]) == pytest.approx((robot.lower[j], robot.upper[j]))
        assert tuple(model.actuator_ctrlrange[aid]) == pytest.approx((robot.lower[j], robot.upper[j]))
    assert robot.lower["2"] == -3.0


def test_a_nan_action_never_reaches_the_robot_as_a_hold(tmp_path, no_prompt):
    """GET's postprocessor refuses a NaN delta action (it used to zero it: the hand held still, no guard fired)."""
    from lerobot_get.errors import ActionError

    hand = get_hand("139")
    pre, post = make_get_pre_post_processors(demo_schema_config("small"))
    with DynamixelEmulator(_ids("139")) as emu:
        robot = _robot(emu, tmp_path)
        robot.connect()  # attaches the hand for the processors
        obs = robot.get_observation()
        pre({"observation.state": torch.tensor([[obs[f"{j}.pos"] for j in hand.joint_names]])})
        before = len(emu.received)
        delta = torch.zeros(1, 16)
        delta[0, 3] = float("nan")
        with pytest.raises(ActionError, match=r"not finite \(1 of 11 values NaN or inf, first nan at index \(3,\)\)"):
            post(delta)
        assert len(emu.received) == before  # nothing went on the bus
        robot.disconnect()


@pytest.mark.parametrize("setting, message", [
    ({"temperature_limit_c": 1000}, r"robot.temperature_limit_c must be a whole number in \[1, 80\] C, got 1000"),
    ({"current_limit_ma": 0}, r"robot.current_limit_ma must be a whole number in \[1, 1750\] mA, got 0"),
    ({"current_limit_ma": 5000}, r"robot.current_limit_ma must be a whole number in \[1, 1750\] mA, got 5000"),
    ({"retries": -1}, r"robot.retries must be a whole number in \[0, 10\], got -1"),
    ({"p_gain": 0}, r"robot.p_gain must be a whole number in \[1, 16383\], got 0"),
    ({"d_gain": 20000}, r"robot.d_gain must be a whole number in \[0, 16383\], got 20000"),
    ({"side_gain_scale": 3.0}, r"robot.side_gain_scale must be in \(0, 1\], got 3.0"),
    ({"baudrate": 123}, r"robot.baudrate must be one the X series speaks"),
    ({"max_relative_target": 10.0}, r"robot.max_relative_target must be in \(0, pi\] rad, got 10.0"),
])
def test_robot_settings_outside_the_motors_range_are_refused(setting, message):
    with pytest.raises(ValueError, match=message):
        LeapHandConfig(port="/dev/null", hand="139", **setting)


def _calibration(ids, offset=0):
    return {str(i): {"id": i, "drive_mode": 0, "homing_offset": offset, "range_min": 0, "range_max": 4095}
            for i in ids}


@pytest.mark.parametrize("calibration, message", [
    (_calibration(_ids("001")),
     r"is for motors \['0', '1', .*'15'\], but hand 139 has .* \(another variant's file\?\)"),
    (_calibration(_ids("139"), offset=10**9), r"motor\(s\) \['0', '1', .*\] have a wrong id, drive mode or a homing "
                                              r"offset past one turn \(\|offset\| > 4095 ticks\).*; delete it and run "
                                              r"lerobot-calibrate"),
    ("{not json", r"is unreadable \(.*\); delete it and run lerobot-calibrate"),
    ({"0": {"id": "zero"}}, r"is unreadable"),
])
def test_a_calibration_file_for_other_motors_or_offsets_is_refused(tmp_path, calibration, message):
    from lerobot_get.errors import RobotError

    path = tmp_path / "test.json"
    path.write_text(calibration if isinstance(calibration, str) else json.dumps(calibration))
    with pytest.raises(RobotError, match=message) as refused:
        LeapHand(LeapHandConfig(port="/dev/null", hand="139", id="test", calibration_dir=tmp_path))
    assert "\n" not in str(refused.value)
    path.write_text(json.dumps(_calibration(_ids("139"), offset=-1800)))  # a real half-turn homing: accepted
    assert LeapHand(LeapHandConfig(port="/dev/null", hand="139", id="test", calibration_dir=tmp_path)).calibration
