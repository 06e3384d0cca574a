import importlib.metadata
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest


def test_distribution_name_keeps_underscores():
    # LeRobot matches the raw metadata Name against "lerobot_policy_"; a hyphenated name is skipped.
    assert importlib.metadata.distribution("lerobot_policy_get").metadata["Name"] == "lerobot_policy_get"


def test_lerobot_discovers_the_package():
    code = (
        "import sys\n"
        "from lerobot.utils.import_utils import register_third_party_plugins\n"
        "assert 'lerobot_get' not in sys.modules\n"
        "register_third_party_plugins()\n"
        "assert 'lerobot_policy_get' in sys.modules and 'lerobot_get' in sys.modules, "
        "sorted(m for m in sys.modules if 'get' in m)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_console_script_is_installed():
    script = Path(sys.executable).parent / "lerobot-get"
    out = subprocess.run([str(script), "hand", "list", "--split", "new_graph"], capture_output=True, text=True,
                         check=True)
    assert "139" in out.stdout


def test_our_error_is_found_in_a_chain_and_nothing_else_is():
    from lerobot_get.errors import HandError
    from lerobot_get.robots import LeapHandConfig
    from lerobot_policy_get import ours

    def chained(inner):  # what draccus and LeRobot's make_robot_from_config wrap it in
        try:
            try:
                inner()
            except Exception as e:
                raise ValueError(f"Error creating robot with config ...: {e}") from e
        except ValueError as e:
            return e

    def unknown_hand():
        raise HandError("unknown hand id '999'")

    assert str(ours(chained(unknown_hand))) == "unknown hand id '999'"
    setting = ours(chained(lambda: LeapHandConfig(backend="sim", temperature_limit_c=1000)))
    assert str(setting) == "robot.temperature_limit_c must be a whole number in [1, 80] C, got 1000"
    assert ours(chained(lambda: np.zeros(3).reshape(2))) is None  # a ValueError raised outside lerobot_get
    assert ours(chained(lambda: {}["x"])) is None


@pytest.mark.slow
def test_lerobot_clis_print_our_errors_as_one_line(tmp_path):
    from conftest import run_lerobot

    for setting, message in [
        ("--robot.temperature_limit_c=1000", "robot.temperature_limit_c must be a whole number in [1, 80] C, got 1000"),
        ("--robot.hand=999", "unknown hand id '999': GET-Zero ids run from 001 to 633"),
    ]:
        result = run_lerobot("lerobot-calibrate", "--robot.type=leap_hand", "--robot.port=/dev/null", setting,
                             cwd=tmp_path)
        assert result.returncode == 1 and "Traceback" not in result.stderr, result.stderr[-3000:]
        assert result.stderr.splitlines()[-1] == f"lerobot-calibrate: error: {message}"
