"""The control-rate guard: a LEAP hand driven at another rate than it is set up for (20 Hz) is refused."""

import re
from pathlib import Path

import pytest
from conftest import run_lerobot

from lerobot_get.errors import RobotError
from lerobot_get.robots import LeapHand, LeapHandConfig
from lerobot_get.robots.control_rate import WINDOW, ControlRateGuard

SHIPPED_GET = Path(__file__).resolve().parents[2] / "checkpoints" / "policies" / "get"


def _run(guard: ControlRateGuard, hz: float, frames: int, start: float = 0.0) -> float:
    t = start
    for _ in range(frames):
        guard.tick(t)
        t += 1 / hz
    return t


def test_a_loop_at_the_set_rate_passes_a_pause_or_a_late_frame_does_not_count():
    guard = ControlRateGuard(20, "--robot.control_rate_hz")
    t = _run(guard, 20, 3 * WINDOW)
    assert guard.measured_hz() == pytest.approx(20)
    _run(guard, 20, WINDOW, start=t + 10.0)  # an episode reset between two frames
    guard.tick(guard._last + 0.2)  # one late frame
    assert guard.measured_hz() == pytest.approx(20)


@pytest.mark.parametrize("hz", [30, 10])
def test_another_rate_is_refused_naming_both_rates_and_the_override(hz):
    guard = ControlRateGuard(20, "--robot.control_rate_hz")
    with pytest.raises(RobotError) as e:
        _run(guard, hz, WINDOW + 1)
    message = str(e.value)
    assert "\n" not in message and f"runs at {hz}.0 Hz" in message and "set up for 20 Hz" in message
    assert f"--robot.control_rate_hz={hz}" in message
    _run(ControlRateGuard(hz, "--robot.control_rate_hz"), hz, 3 * WINDOW)  # the explicit override accepts it


def test_the_robot_config_takes_the_override_and_refuses_a_bad_one():
    assert LeapHand(LeapHandConfig(backend="sim", hand="139")).control_rate.expected_hz == 20
    assert LeapHand(LeapHandConfig(backend="sim", hand="139", control_rate_hz=30)).control_rate.expected_hz == 30
    with pytest.raises(ValueError, match="control_rate_hz must be > 0 Hz"):
        LeapHandConfig(backend="sim", hand="139", control_rate_hz=0)


def _rollout(tmp_path, *args):
    return run_lerobot("lerobot-rollout", "--robot.type=leap_hand", "--robot.backend=sim", "--robot.hand=139",
                       f"--policy.path={SHIPPED_GET}", "--device=cpu", "--duration=2", "--play_sounds=false",
                       "--return_to_initial_position=false", *args, cwd=tmp_path)


@pytest.mark.slow
def test_lerobot_rollout_at_its_default_30_fps_refuses_and_runs_with_the_override(cached_grasps, tmp_path):
    cached_grasps("139")
    refused = _rollout(tmp_path)  # lerobot-rollout's default --fps=30
    assert refused.returncode != 0
    errors = re.findall(r"^lerobot-rollout: error: (.*)", refused.stderr, re.M)  # one line, no traceback
    assert "Traceback" not in refused.stderr, refused.stderr[-3000:]
    assert errors and "set up for 20 Hz" in errors[-1] and re.search(r"runs at (2[89]|3[01])\.\d Hz", errors[-1]), \
        (refused.stdout + refused.stderr)[-3000:]
    ran = _rollout(tmp_path, "--robot.control_rate_hz=30")
    assert ran.returncode == 0, (ran.stdout + ran.stderr)[-3000:]
