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
            made[hand_id, physics] = generate_grasps(get_hand(hand_id), physics, GraspSearch(attempts=24),
                                                     progress=False)[0]
        return made[hand_id, physics]

    return get


@pytest.fixture(scope="session")
def cached_grasps(small_grasps):
    """``cached_grasps(id)``: the quick caches saved where the simulator looks (envs built the usual way)."""
    from lerobot_get.hands import get_hand
    from lerobot_get.sim.grasps import GraspSearch, cache_path, save_grasps

    def cache(hand_id: str) -> None:
        save_grasps(small_grasps(hand_id), cache_path(get_hand(hand_id), "fast", GraspSearch()))

    return cache


@pytest.fixture
def user_home(tmp_path, monkeypatch):
    """A private $LEROBOT_GET_HOME so user-hand tests never touch the real one."""
    home = tmp_path / "lerobot_get_home"
    monkeypatch.setenv("LEROBOT_GET_HOME", str(home))
    return home


# 6 episodes of 50 steps per hand, 4 simulated together: two parts per hand, the second one short.
def _small_collection():
    from lerobot_get.datasets.collect import CollectConfig

    return CollectConfig(hours=6 * 50 / 20 / 3600, num_envs=4, episode_steps=50, threads=1)


SMALL_COLLECTION = _small_collection()


def shipped_experts(*ids):
    from lerobot_get.experts.policy import resolve_expert

    return {i: resolve_expert(f"expert:{i}") for i in ids}


def prime_grasps(*hand_ids: str, attempts: int = 64) -> None:
    """Fill the default grasp caches of these hands by a quicker search (what collect and eval load)."""
    from lerobot_get.hands import get_hand
    from lerobot_get.sim.grasps import GraspSearch, cache_path, generate_grasps, save_grasps

    for hand_id in hand_ids:
        hand = get_hand(hand_id)
        if not cache_path(hand, "fast", GraspSearch()).exists():
            grasps, _ = generate_grasps(hand, "fast", GraspSearch(attempts=attempts), progress=False)
            save_grasps(grasps, cache_path(hand, "fast", GraspSearch()))


@pytest.fixture(scope="session")
def primed_grasps():
    """The default grasp caches of 001 and 009, filled by a quicker search (the collector loads them)."""
    prime_grasps("001", "009")


@pytest.fixture(scope="session")
def demos(tmp_path_factory, primed_grasps):
    """One demo dataset of the shipped 001 and 009 experts: (root, collection summary)."""
    from lerobot_get.datasets.collect import collect
    from lerobot_get.hands import get_hand

    out = tmp_path_factory.mktemp("demos") / "two_hands"
    summary = collect([get_hand("001"), get_hand("009")], shipped_experts("001", "009"), out, SMALL_COLLECTION,
                      progress=False)
    return out, summary


def run_lerobot(command, *args, **kwargs):
    """A LeRobot console script of this environment, offline, as a user would run it."""
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ, HF_HUB_OFFLINE="1", PYTHONWARNINGS="ignore")
    return subprocess.run([str(Path(sys.executable).parent / command), *args], env=env, capture_output=True, text=True,
                          timeout=600, check=False, **kwargs)


@pytest.fixture(scope="session")
def trained_get(demos, tmp_path_factory):
    """A small GET trained for 4 steps on the demo dataset by the real ``lerobot-train``: its checkpoint folder."""
    root, _ = demos
    out = tmp_path_factory.mktemp("train") / "run"
    result = run_lerobot("lerobot-train", "--policy.type=get", "--policy.preset=small",
                         "--dataset.repo_id=local/two_hands", f"--dataset.root={root}", "--policy.device=cpu",
                         "--policy.push_to_hub=false", "--wandb.enable=false", "--steps=4", "--batch_size=8",
                         "--save_freq=4", "--num_workers=0", "--log_freq=2", f"--output_dir={out}", cwd=out.parent)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    return out / "checkpoints" / "000004" / "pretrained_model"


@pytest.fixture(scope="session")
def ray_cluster(session_home):
    """A local Ray cluster of this machine with 2 CPUs (two one-thread workers), started after
    $LEROBOT_GET_HOME is set so its workers share the run's grasp caches; ``--ray`` jobs run there."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()
