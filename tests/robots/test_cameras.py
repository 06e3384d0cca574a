"""``--robot.cameras``: the twin's rendered camera through a real ``lerobot-record``, LeRobot's camera factory on
the real (emulated) hand, and camera configs that cannot work refused in one line."""

import math
import os
import re
import struct
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from conftest import run_lerobot
from dynamixel_emulator import ADDR, DynamixelEmulator
from lerobot.cameras import Camera, CameraConfig
from lerobot.cameras.opencv import OpenCVCameraConfig

from lerobot_get.errors import RobotError
from lerobot_get.hands import get_hand
from lerobot_get.robots import LeapHand, LeapHandConfig, LeapTwinCameraConfig
from lerobot_get.robots.config_leap_hand_leader import LeapHandLeaderConfig
from lerobot_get.robots.leap_hand_leader import LeapHandLeader

TICKS_PER_RAD = 4096 / (2 * math.pi)


def _ids(hand_id):
    return [int(j) for j in get_hand(hand_id).joint_names]


@pytest.mark.slow
def test_lerobot_record_on_the_twin_with_its_camera_writes_video_of_that_size(tmp_path, monkeypatch, cached_grasps):
    """A leader closes joint 1 while ``lerobot-record`` records the twin and its camera; then ``demos import``."""
    from lerobot.datasets import LeRobotDataset

    cached_grasps("139")
    monkeypatch.setattr("builtins.input", lambda *args: "")  # Enter at the leader's homing
    with DynamixelEmulator(_ids("139")) as leader:
        teleop = LeapHandLeader(LeapHandLeaderConfig(port=leader.port, hand="139", id="l",
                                                     calibration_dir=tmp_path / "l"))
        teleop.connect()
        teleop.disconnect()
        struct.pack_into("<i", leader.motors[1].table, ADDR["present"], 2048 + round(1.2 * TICKS_PER_RAD))
        root = tmp_path / "recorded"
        result = run_lerobot(
            "lerobot-record", "--robot.type=leap_hand", "--robot.backend=sim", "--robot.hand=139",
            "--robot.cameras={scene: {type: leap_twin, width: 160, height: 120, azimuth: 120}}",
            "--teleop.type=leap_hand_leader", f"--teleop.port={leader.port}", "--teleop.hand=139", "--teleop.id=l",
            f"--teleop.calibration_dir={tmp_path / 'l'}", "--dataset.repo_id=local/cam", f"--dataset.root={root}",
            "--dataset.single_task=rotate", "--dataset.fps=20", "--dataset.num_episodes=1",
            "--dataset.episode_time_s=1.5", "--dataset.reset_time_s=0", "--dataset.push_to_hub=false",
            "--dataset.video=true", "--play_sounds=false", cwd=tmp_path)
        assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]

    dataset = LeRobotDataset("local/cam", root=root)
    feature = dataset.features["observation.images.scene"]
    assert feature["dtype"] == "video" and tuple(feature["shape"]) == (120, 160, 3), feature
    assert dataset.meta.video_keys == ["observation.images.scene"] and dataset.num_frames >= 10
    assert list((root / "videos" / "observation.images.scene").rglob("*.mp4"))
    first, last = (dataset[i]["observation.images.scene"].numpy() for i in (0, dataset.num_frames - 1))
    assert first.shape == (3, 120, 160) and first.std() > 0.05  # the hand and the cube, not a blank frame
    assert np.abs(last - first).mean() > 0.005  # joint 1 closed by 1.2 rad between them: the picture changed
    state = np.stack(dataset.hf_dataset.with_format("numpy")["observation.state"])
    assert state[-1, get_hand("139").joint_names.index("1")] > 0.5

    out = tmp_path / "demos"
    imported = subprocess.run([str(Path(sys.executable).parent / "lerobot-get"), "demos", "import", str(root),
                               "--hand", "139", "--out", str(out)], capture_output=True, text=True, timeout=300,
                              check=False)
    assert imported.returncode == 0, imported.stderr[-3000:]
    dropped = [line for line in imported.stderr.splitlines() if "observation.images.scene" in line]
    assert len(dropped) == 1 and "not carried" in dropped[0], imported.stderr
    assert not LeRobotDataset("local/demos", root=out).meta.video_keys


@CameraConfig.register_subclass("test_pattern")
@dataclass(kw_only=True)
class PatternCameraConfig(CameraConfig):
    """A stand-in for a physical camera (none exists here), made by LeRobot's ``make_cameras_from_configs``."""

    fail: bool = False


class PatternCamera(Camera):
    """Frames of one grey level that rises by one each read."""

    def __init__(self, config):
        super().__init__(config)
        self.config, self.frames, self.connected = config, 0, False

    @property
    def is_connected(self):
        return self.connected

    @staticmethod
    def find_cameras():
        return []

    def connect(self, warmup=True):
        if self.config.fail:
            raise ConnectionError("no such device\n(unplugged?)")
        self.connected = True

    def read(self):
        self.frames += 1
        return np.full((self.height, self.width, 3), self.frames % 256, dtype=np.uint8)

    async_read = read

    def read_latest(self, max_age_ms=500):
        return self.read()

    def disconnect(self):
        self.connected = False


def test_the_real_hand_reads_its_cameras_with_the_joints_and_a_failing_one_leaves_the_motors_alone(tmp_path,
                                                                                                   monkeypatch):
    monkeypatch.setattr("builtins.input", lambda *args: "")
    with DynamixelEmulator(_ids("139")) as emu:
        cams = {"wrist": PatternCameraConfig(width=32, height=24, fps=20)}
        robot = LeapHand(LeapHandConfig(port=emu.port, hand="139", id="h", calibration_dir=tmp_path, cameras=cams))
        assert robot.observation_features["wrist"] == (24, 32, 3)
        assert [k for k in robot.observation_features if k != "wrist"] == [f"{j}.pos" for j in robot.joints]
        robot.connect()
        assert robot.is_connected
        obs = robot.get_observation()
        assert obs["wrist"].shape == (24, 32, 3) and obs["wrist"].dtype == np.uint8 and "1.pos" in obs
        assert robot.get_observation()["wrist"][0, 0, 0] == obs["wrist"][0, 0, 0] + 1  # a new frame each step
        robot.disconnect()
        assert not robot.cameras["wrist"].is_connected and not robot.backend.bus.is_connected

        before = len(emu.received)
        cams = {"wrist": PatternCameraConfig(width=32, height=24, fps=20),
                "top": PatternCameraConfig(width=32, height=24, fps=20, fail=True)}
        robot = LeapHand(LeapHandConfig(port=emu.port, hand="139", id="h", calibration_dir=tmp_path, cameras=cams))
        with pytest.raises(RobotError) as e:
            robot.connect()
        assert str(e.value) == ("robot.cameras.top (test_pattern) cannot connect: ConnectionError: no such device "
                                "(unplugged?)")
        assert len(emu.received) == before and not robot.backend.bus.is_connected  # cameras first: no packet was sent
        assert not robot.cameras["wrist"].is_connected  # the one that had connected is closed again


@pytest.mark.parametrize(("backend", "camera", "message"), [
    ("real", LeapTwinCameraConfig(), r"robot.cameras.cam is a leap_twin camera, a render of the MuJoCo twin: it needs "
                                     r"--robot.backend=sim \(on the real hand use opencv or intelrealsense\)"),
    ("sim", LeapTwinCameraConfig(width=0), r"robot.cameras.cam \(leap_twin\) needs width and height in pixels \(the "
                                           r"recorded frame size\) and fps, got width=0 height=240 fps=20"),
    ("real", OpenCVCameraConfig(index_or_path=0, width=640, height=480), r"robot.cameras.cam \(opencv\) needs .* "
                                                                         r"got width=640 height=480 fps=None"),
    ("sim", {"type": "opencv"}, r"robot.cameras.cam must be a camera config with a type"),
])
def test_camera_configs_that_cannot_work_are_refused_in_one_line(backend, camera, message):
    with pytest.raises(RobotError, match=message) as e:
        LeapHandConfig(backend=backend, port="/dev/ttyUSB0", hand="139", cameras={"cam": camera})
    assert "\n" not in str(e.value)


def test_a_camera_library_that_is_missing_is_named_in_one_line():
    pytest.importorskip("lerobot.cameras.realsense")
    from lerobot.cameras.realsense import RealSenseCameraConfig
    from lerobot.utils.import_utils import _pyrealsense2_available

    if _pyrealsense2_available:
        pytest.skip("pyrealsense2 is installed here")
    config = LeapHandConfig(port="/dev/ttyUSB0", hand="139", cameras={
        "top": RealSenseCameraConfig(serial_number_or_name="123", width=640, height=480, fps=30)})
    with pytest.raises(RobotError, match=r"^robot.cameras.top \(intelrealsense\) cannot be made: ImportError: "
                                         r"'pyrealsense2' is required but not installed") as e:
        LeapHand(config)
    assert "\n" not in str(e.value)


def test_a_camera_that_will_not_open_is_named_and_the_twin_closed(cached_grasps, tmp_path):
    cached_grasps("139")
    missing = tmp_path / "no_such_camera"
    robot = LeapHand(LeapHandConfig(backend="sim", hand="139", cameras={
        "scene": LeapTwinCameraConfig(width=64, height=48),
        "wrist": OpenCVCameraConfig(index_or_path=missing, width=640, height=480, fps=30)}))
    with pytest.raises(RobotError) as e:
        robot.connect()
    assert str(e.value).startswith(f"robot.cameras.wrist (opencv) cannot connect: ConnectionError: Failed to open "
                                   f"OpenCVCamera({missing})")
    assert "\n" not in str(e.value) and robot.backend.twin is None and not robot.cameras["scene"].is_connected


@pytest.mark.slow
def test_lerobot_record_refuses_a_bad_camera_in_one_line(tmp_path):
    result = run_lerobot(
        "lerobot-record", "--robot.type=leap_hand", "--robot.port=/dev/ttyUSB0", "--robot.hand=139",
        "--robot.cameras={scene: {type: leap_twin}}", "--teleop.type=leap_hand_leader", "--teleop.port=/dev/ttyUSB1",
        "--dataset.repo_id=local/x", f"--dataset.root={tmp_path / 'x'}", "--dataset.single_task=rotate",
        "--dataset.fps=20", "--dataset.push_to_hub=false", cwd=tmp_path)
    assert result.returncode != 0
    errors = re.findall(r"^lerobot-record: error: (.*)", result.stderr, re.M)  # one line, no traceback
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    assert errors and "is a leap_twin camera" in errors[-1] and "--robot.backend=sim" in errors[-1], \
        (result.stdout + result.stderr)[-3000:]
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_lerobot_rollout_of_get_on_the_twin_records_its_camera(cached_grasps, tmp_path):
    """GET takes the joints; the camera frame rides along into the rollout dataset's video."""
    from lerobot.datasets import LeRobotDataset

    cached_grasps("139")
    root = tmp_path / "rollout"
    result = run_lerobot(
        "lerobot-rollout", "--robot.type=leap_hand", "--robot.backend=sim", "--robot.hand=139",
        "--robot.cameras={scene: {type: leap_twin, width: 96, height: 64}}",
        f"--policy.path={Path(__file__).resolve().parents[2] / 'checkpoints' / 'policies' / 'get'}", "--device=cpu",
        "--fps=20", "--duration=3", "--play_sounds=false", "--return_to_initial_position=false",
        "--strategy.type=episodic", "--dataset.repo_id=local/rollout_cam", f"--dataset.root={root}",
        "--dataset.single_task=rotate", "--dataset.fps=20", "--dataset.push_to_hub=false",
        "--dataset.episode_time_s=1.5", "--dataset.num_episodes=1", "--dataset.reset_time_s=0", cwd=tmp_path)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    dataset = LeRobotDataset("local/rollout_cam", root=root)
    assert tuple(dataset.features["observation.images.scene"]["shape"]) == (64, 96, 3) and dataset.num_frames >= 10
    assert dataset[dataset.num_frames - 1]["observation.images.scene"].shape == (3, 64, 96)


def test_without_offscreen_opengl_the_twin_camera_says_what_to_set(cached_grasps):
    cached_grasps("139")
    script = ("from lerobot_get.robots import LeapHand, LeapHandConfig, LeapTwinCameraConfig\n"
              "robot = LeapHand(LeapHandConfig(backend='sim', hand='139', cameras={'scene': "
              "LeapTwinCameraConfig(width=64, height=48)}))\n"
              "try:\n    robot.connect()\n"
              "except Exception as e:\n    print(type(e).__name__, '|', e, '|', robot.backend.twin)\n")
    # A display that is not there (lerobot_get picks EGL itself only when DISPLAY is unset): MuJoCo tries GLFW.
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")} | {"DISPLAY": ":987"}
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=300,
                            check=False)
    assert result.stdout.count(" | ") == 2, result.stdout + result.stderr[-2000:]
    kind, message, twin = result.stdout.strip().split(" | ")
    assert kind == "RobotError" and twin == "None", result.stdout + result.stderr[-2000:]
    assert message.startswith("LeapTwinCamera(64x48): MuJoCo cannot render offscreen (")
    assert message.endswith("set MUJOCO_GL=egl (or osmesa)") and "\n" not in message
