"""``lerobot-get eval --policy get:OWNER/NAME``: a policy by Hub repo id, from a pre-filled local Hub cache
(HF_HUB_OFFLINE=1, no network), scores the same as the same folder on disk."""

import json
from pathlib import Path

import pytest
from test_install import fill_hub_cache

from lerobot_get.cli import main

SHIPPED_GET = Path(__file__).resolve().parents[2] / "checkpoints" / "policies" / "get"


@pytest.fixture
def hub_cache(tmp_path, monkeypatch):
    cache = tmp_path / "hub"
    monkeypatch.setenv("HF_HUB_CACHE", str(cache))
    monkeypatch.setattr("huggingface_hub.constants.HF_HUB_CACHE", str(cache))
    monkeypatch.setattr("huggingface_hub.constants.HF_HUB_OFFLINE", True)
    return cache


def _eval(policy: str, capsys) -> dict:
    assert main(["eval", "--hand", "139", "--policy", policy, "--envs", "2", "--steps", "12", "--seed", "3",
                 "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_eval_takes_a_hub_repo_id_from_the_local_cache(hub_cache, cached_grasps, capsys):
    cached_grasps("139")
    fill_hub_cache(hub_cache, "someone/get-leap", SHIPPED_GET)
    by_id, by_folder = _eval("get:someone/get-leap", capsys), _eval(f"get:{SHIPPED_GET}", capsys)
    assert by_id["deg_per_s"] == by_folder["deg_per_s"] and by_id["drops_per_min"] == by_folder["drops_per_min"]
    # Not in the cache, offline: one line naming the policy, no traceback.
    assert main(["eval", "--hand", "139", "--policy", "get:someone/not-cached", "--envs", "2", "--steps", "12"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("lerobot-get: error:") and "someone/not-cached" in err and "\n" not in err
