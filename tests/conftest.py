import os

import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session", autouse=True)
def session_home(tmp_path_factory):
    """Grasp caches and other user files of the whole run live in a temporary $LEROBOT_GET_HOME."""
    home = tmp_path_factory.mktemp("lerobot_get_home")
    previous = os.environ.get("LEROBOT_GET_HOME")
    os.environ["LEROBOT_GET_HOME"] = str(home)
    yield home
    if previous is None:
        os.environ.pop("LEROBOT_GET_HOME", None)
    else:
        os.environ["LEROBOT_GET_HOME"] = previous


@pytest.fixture(scope="session")
def small_grasps():
    """Quick grasp caches (24 attempts per cube scale) for task tests, per (hand, physics)."""
    from lerobot_get.hands import get_hand
    from lerobot_get.sim.grasps import GraspSearch, generate_grasps

    made = {}

    def get(hand_id: str, physics: str = "fast"):
        if (hand_id, physics) not in made:
            made[hand_id, physics] = generate_grasps(get_hand(hand_id), physics, GraspSearch(attempts=24), progress=False)[0]
        return made[hand_id, physics]

    return get


@pytest.fixture
def user_home(tmp_path, monkeypatch):
    """A private $LEROBOT_GET_HOME so user-hand tests never touch the real one."""
    home = tmp_path / "lerobot_get_home"
    monkeypatch.setenv("LEROBOT_GET_HOME", str(home))
    return home
