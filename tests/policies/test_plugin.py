import importlib.metadata
import subprocess
import sys
from pathlib import Path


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
