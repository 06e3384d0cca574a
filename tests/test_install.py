"""The package as a user installs it: a wheel built from pyproject.toml, installed into an empty virtualenv
outside the repository, run from a directory outside the checkout; and the Hub-cache fallback of
``lerobot_get.paths`` for what the wheel does not carry (shipped experts, policies by repo id)."""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

from lerobot_get import paths

REPO = Path(__file__).resolve().parent.parent
POLICY = REPO / "checkpoints" / "policies" / "get"
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "model_card.md", "hand_configs", "lerobot_get",
           "lerobot_policy_get")


def fill_hub_cache(cache: Path, repo_id: str, folder: Path, commit: str = "0" * 40) -> Path:
    """Lay ``folder`` out as the local Hub cache's snapshot of model repo ``repo_id`` (what ``hf download``
    leaves behind), so offline loads find it. Returns the snapshot folder."""
    repo = cache / f"models--{repo_id.replace('/', '--')}"
    snapshot = repo / "snapshots" / commit
    shutil.copytree(folder, snapshot, ignore=shutil.ignore_patterns("__pycache__"))
    (repo / "refs").mkdir(parents=True)
    (repo / "refs" / "main").write_text(commit)
    return snapshot


@pytest.fixture
def wheel(tmp_path_factory) -> Path:
    """The wheel, built from a copy of the sources (no build/ or egg-info left in the checkout)."""
    src, out = tmp_path_factory.mktemp("src"), tmp_path_factory.mktemp("wheel")
    for name in SOURCES:
        (shutil.copytree if (REPO / name).is_dir() else shutil.copy)(
            REPO / name, src / name, **({"symlinks": True, "ignore": shutil.ignore_patterns("__pycache__")}
                                        if (REPO / name).is_dir() else {}))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(out),
                    str(src)], check=True, capture_output=True)
    (built,) = out.glob("lerobot_policy_get-*.whl")
    return built


@pytest.mark.slow
def test_the_wheel_works_installed_outside_the_checkout(wheel, tmp_path):
    import zipfile

    names = zipfile.ZipFile(wheel).namelist()
    for data in ("lerobot_get/hand_configs/leap_v1.yaml", "lerobot_get/hand_configs/splits.yaml",
                 "lerobot_get/hand_configs/random_extensions.yaml", "lerobot_get/model_card.md"):
        assert data in names, f"{data} is not in the wheel"
    assert any(n.endswith("licenses/LICENSE") for n in names)

    # An empty virtualenv; the dependencies (lerobot, mujoco, torch...) are this one's, put on its path
    # without this environment's .pth files (so the checkout's editable install is not seen).
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=False)
    site = next((env_dir / "lib").glob("python3*/site-packages"))
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    python, bin_dir = env_dir / "bin" / "python", env_dir / "bin"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-index", "-q",
                    str(wheel)], check=True, capture_output=True)

    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env |= {"HF_HUB_OFFLINE": "1", "HF_HUB_CACHE": str(tmp_path / "hub"), "LEROBOT_GET_HOME": str(tmp_path / "home"),
            "PATH": f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"}

    def run(*args):
        r = subprocess.run(args, cwd=work, env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        return r.stdout

    where = run(str(python), "-c", "import lerobot_get, lerobot_get.paths as p; print(lerobot_get.__file__); "
                                   "print(p.HAND_CONFIGS)")
    assert str(REPO) not in where and str(site) in where, where
    shown = json.loads(run(str(bin_dir / "lerobot-get"), "hand", "show", "001", "--json"))
    assert shown["id"] == "001" and len(shown["joints"]) == 16
    run(str(bin_dir / "lerobot-get"), "hand", "export", "139", "--format", "mjcf", "--out", str(work / "export"))
    assert (work / "export" / "139.xml").stat().st_size > 1000

    # A policy folder outside the checkout loads, through LeRobot's plugin discovery of the installed wheel.
    shutil.copytree(POLICY, work / "get")
    out = run(str(python), "-c", "from lerobot.utils.import_utils import register_third_party_plugins; "
                                 "register_third_party_plugins(); "
                                 "from lerobot.policies.factory import get_policy_class; "
                                 "p = get_policy_class('get').from_pretrained('get'); "
                                 "import lerobot_get; print(type(p).__module__, lerobot_get.__file__)")
    assert "lerobot_get.policies.get.modeling_get" in out and str(site) in out, out


def test_shipped_experts_come_from_the_checkout_else_the_hub_cache(tmp_path, monkeypatch):
    assert paths.shipped_experts() == REPO / "checkpoints" / "experts"
    # No checkout: the cached snapshot of the experts' repo, and an absent folder when it is not cached.
    monkeypatch.setattr(paths, "CHECKOUT", tmp_path / "installed")
    monkeypatch.setenv("HF_HUB_CACHE", str(tmp_path / "hub"))
    monkeypatch.setattr("huggingface_hub.constants.HF_HUB_CACHE", str(tmp_path / "hub"))
    assert not paths.shipped_experts().exists()
    expert = tmp_path / "experts"
    shutil.copytree(REPO / "checkpoints" / "experts" / "139", expert / "139")
    snapshot = fill_hub_cache(tmp_path / "hub", paths.EXPERTS_REPO_ID, expert)
    assert paths.shipped_experts() == snapshot
    assert (paths.SHIPPED_EXPERTS / "139" / "policy.pt").is_file()


def test_a_pretrained_spec_is_a_checkpoint_folder_or_a_repo_id(tmp_path):
    assert paths.pretrained(POLICY) == str(POLICY)
    assert paths.pretrained("someone/get-leap") == "someone/get-leap"
    with pytest.raises(ValueError, match="no config.json"):
        paths.pretrained(tmp_path)
    for bad in ("not/a/repo", "missing_folder", "./x/y"):
        with pytest.raises(ValueError, match="neither a checkpoint folder on disk nor a Hub repo id"):
            paths.pretrained(bad)


def test_the_licence_is_mit_everywhere_it_is_stated():
    import tomllib

    assert tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["license"] == "MIT"
    assert (REPO / "LICENSE").read_text().startswith("MIT License")
    for card in sorted((REPO / "checkpoints" / "policies").glob("*/README.md")):
        front = card.read_text().split("---")[1]
        assert "license: mit" in front.splitlines(), f"{card}: its front matter does not say license: mit"
