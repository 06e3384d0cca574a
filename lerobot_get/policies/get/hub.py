"""Publishing a GET checkpoint: the ``pretrained_model`` folder as a Hugging Face Hub model repo."""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

from huggingface_hub import HfApi

from lerobot_get.errors import LerobotGetError

REQUIRED = ("config.json", "model.safetensors", "policy_preprocessor.json", "policy_postprocessor.json")
# What lerobot-train's push_model_to_hub uploads (weights, configs, processors' state, the card).
ALLOW = ["*.safetensors", "*.json", "*.yaml", "*.md"]


def push_policy(folder: str | Path, repo_id: str, private: bool = False) -> str:
    """Upload a GET checkpoint folder (config, weights, processors, its ``README.md`` model card) as
    the model repo ``repo_id``; ``--policy.path=<repo_id>`` then loads it anywhere. The folder must
    load as a GETPolicy first, so a broken one is never published. Returns the repo's URL."""
    from lerobot_get.policies.get.modeling_get import GETPolicy

    folder = Path(folder)
    missing = [name for name in REQUIRED if not (folder / name).is_file()]
    if missing:
        raise LerobotGetError(f"{folder} is not a GET checkpoint folder: {', '.join(missing)} missing")
    try:
        with contextlib.redirect_stdout(sys.stderr):  # LeRobot prints where it loads from
            GETPolicy.from_pretrained(str(folder))
    except (OSError, ValueError, KeyError) as e:
        raise LerobotGetError(f"{folder} does not load as a GET policy: {str(e).splitlines()[0]}") from None
    if not (folder / "README.md").is_file():
        raise LerobotGetError(f"{folder} has no README.md model card (training data, results, usage); write one first")
    api = HfApi()
    repo = api.create_repo(repo_id=repo_id, private=private, exist_ok=True)
    api.upload_folder(repo_id=repo_id, repo_type="model", folder_path=str(folder), allow_patterns=ALLOW,
                      ignore_patterns=["*.tmp", "*.log"], commit_message=f"Upload GET policy from {folder.name}")
    return str(getattr(repo, "url", None) or f"https://huggingface.co/{repo_id}")
