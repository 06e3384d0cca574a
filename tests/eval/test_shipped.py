"""What a user does with the shipped GET/ET checkpoints: push one to the Hub (faked at its API, no
network), and run one zero-shot on a hand of their own."""

import json
import re
from pathlib import Path

import pytest

from lerobot_get.cli import main
from lerobot_get.paths import SHIPPED_EXPERTS

POLICIES = SHIPPED_EXPERTS.parent / "policies"


def test_policy_push_uploads_the_checkpoint_folder_with_its_card(monkeypatch, capsys, tmp_path):
    from lerobot_get.policies import hub

    calls = {}

    class FakeHub:
        def create_repo(self, **kwargs):
            calls["create_repo"] = kwargs
            return type("Repo", (), {"url": f"https://huggingface.co/{kwargs['repo_id']}"})()

        def upload_folder(self, **kwargs):
            calls["upload_folder"] = kwargs

    monkeypatch.setattr(hub, "HfApi", FakeHub)
    assert main(["policy", "push", str(POLICIES / "et"), "--repo-id", "me/et-leap", "--private"]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("pushed") and "--policy.path=me/et-leap" in printed
    assert calls["create_repo"] == {"repo_id": "me/et-leap", "private": True, "exist_ok": True}
    upload = calls["upload_folder"]
    assert Path(upload["folder_path"]) == POLICIES / "et" and upload["repo_type"] == "model"
    uploaded = {p.name for p in (POLICIES / "et").iterdir()
                if any(p.match(pattern) for pattern in upload["allow_patterns"])}
    assert {"config.json", "model.safetensors", "README.md", "policy_preprocessor.json",
            "policy_postprocessor.json"} <= uploaded

    # a folder that is not a checkpoint, or has no card, is refused before anything is uploaded
    calls.clear()
    assert main(["policy", "push", str(tmp_path), "--repo-id", "me/x"]) == 2
    assert "is not a GET checkpoint folder: config.json" in capsys.readouterr().err
    no_card = tmp_path / "no_card"
    no_card.mkdir()
    for f in (POLICIES / "et").iterdir():
        if f.name != "README.md":
            (no_card / f.name).write_bytes(f.read_bytes())
    assert main(["policy", "push", str(no_card), "--repo-id", "me/x"]) == 2
    assert "has no README.md model card" in capsys.readouterr().err and not calls


def _damaged(name: str, folder: Path) -> Path:
    """A copy of the shipped GET with one fault, as a download cut short or a hand-edited config leaves it."""
    folder.mkdir()
    for f in (POLICIES / "get").iterdir():
        (folder / f.name).write_bytes(f.read_bytes())
    weights, config = folder / "model.safetensors", folder / "config.json"
    if name == "truncated":
        weights.write_bytes(weights.read_bytes()[: weights.stat().st_size // 2])
    elif name == "byte-flipped":
        data = bytearray(weights.read_bytes())
        data[3] ^= 0xFF  # the header's length
        weights.write_bytes(bytes(data))
    elif name == "wrong type":
        config.write_text(json.dumps(json.loads(config.read_text()) | {"n_obs_steps": "many"}))
    else:
        config.write_text(json.dumps(json.loads(config.read_text()) | {"type": "act"}))
    return folder


@pytest.mark.parametrize("fault, message", [
    ("truncated", r"GET checkpoint .*: model\.safetensors is truncated or damaged \(Error while deserializing"),
    ("byte-flipped", r"GET checkpoint .*: model\.safetensors is truncated or damaged \(Error while deserializing"),
    ("wrong type", r"GET checkpoint .* cannot be loaded: `n_obs_steps`: Couldn't parse 'many' into an int"),
    ("act", r".* is not a GET checkpoint: its config.json says type 'act'"),
])
def test_a_damaged_get_checkpoint_is_one_line(cached_grasps, tmp_path, capsys, fault, message):
    cached_grasps("139")
    folder = _damaged(fault, tmp_path / "get")
    assert main(["eval", "--hands", "139", "--policy", f"get:{folder}", "--envs", "1", "--steps", "4"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert re.fullmatch(f"lerobot-get: error: {message}.*", err[-1]) and not any("Traceback" in e for e in err), err


@pytest.mark.slow
def test_your_own_hand_zero_shot_with_the_shipped_get(tmp_path, user_home, capsys):
    from conftest import prime_grasps

    yaml = tmp_path / "my_hand.yaml"
    yaml.write_text("name: my_hand\nremoved_joints: [4, 5, 6, 7, 14]\nextended_links: [mcp_joint]\n")
    assert main(["hand", "add", str(yaml)]) == 0
    capsys.readouterr()
    prime_grasps("my_hand")
    assert main(["eval", "--hand", "my_hand", "--policy", f"get:{POLICIES / 'get'}", "--envs", "2", "--steps", "8",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["hand"] == "my_hand" and result["envs"] == 2 and result["steps"] == 8
    assert isinstance(result["deg_per_s"], float) and result["divergences"] == 0
