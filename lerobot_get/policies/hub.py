"""A GET checkpoint, the ``pretrained_model`` folder: loaded from disk or the Hub, published as a Hub model repo."""

from __future__ import annotations

import contextlib
import json
import sys
from pathlib import Path

from huggingface_hub import HfApi

from lerobot_get.errors import LerobotGetError

REQUIRED = ("config.json", "model.safetensors", "policy_preprocessor.json", "policy_postprocessor.json")
# What lerobot-train's push_model_to_hub uploads (weights, configs, processors' state, the card).
ALLOW = ["*.safetensors", "*.json", "*.yaml", "*.md"]


def load_policy(checkpoint: str | Path):
    """The GETPolicy of a ``pretrained_model`` folder or a Hub repo id (what ``from_pretrained`` takes).

    Args:
        checkpoint: the folder (``config.json``, ``model.safetensors``, the processors) or a repo id.

    Returns:
        The loaded :class:`~lerobot_get.policies.get.modeling_get.GETPolicy`.

    Raises:
        LerobotGetError: one line naming the checkpoint, for anything that keeps it from loading: a
            missing file, a ``config.json`` of another policy type or with fields of the wrong type, a
            truncated or damaged ``model.safetensors``.
    """
    from draccus.utils import DraccusException
    from safetensors import SafetensorError

    from lerobot_get.policies.get.modeling_get import GETPolicy

    config = Path(checkpoint) / "config.json"
    if config.is_file():  # a folder on disk: say what it is before LeRobot lists every field it does not know
        try:
            kind = json.loads(config.read_text()).get("type")
        except (OSError, ValueError, AttributeError) as e:
            raise LerobotGetError(f"GET checkpoint {checkpoint}: config.json is unreadable ({e})") from None
        if kind != "get":
            raise LerobotGetError(f"{checkpoint} is not a GET checkpoint: its config.json says type {kind!r}")
    try:
        with contextlib.redirect_stdout(sys.stderr):  # LeRobot prints where it loads from; stdout may be --json
            return GETPolicy.from_pretrained(str(checkpoint))
    except SafetensorError as e:
        raise LerobotGetError(f"GET checkpoint {checkpoint}: model.safetensors is truncated or damaged ({e})") from None
    except (OSError, ValueError, KeyError, DraccusException) as e:
        raise LerobotGetError(f"GET checkpoint {checkpoint} cannot be loaded: {str(e).splitlines()[0]}") from None


def push_policy(folder: str | Path, repo_id: str, private: bool = False) -> str:
    """Upload a GET checkpoint folder (config, weights, processors, its ``README.md`` model card) as
    the model repo ``repo_id``; ``--policy.path=<repo_id>`` then loads it anywhere. The folder must
    load as a GETPolicy first, so a broken one is never published.

    Args:
        folder: the ``pretrained_model`` folder, with its ``README.md``.
        repo_id: the Hub model repo (created if missing).
        private: create it private.

    Returns:
        The repo's URL.

    Raises:
        LerobotGetError: a required file or the model card is missing, or the folder does not load.
    """
    folder = Path(folder)
    missing = [name for name in REQUIRED if not (folder / name).is_file()]
    if missing:
        raise LerobotGetError(f"{folder} is not a GET checkpoint folder: {', '.join(missing)} missing")
    load_policy(folder)
    if not (folder / "README.md").is_file():
        raise LerobotGetError(f"{folder} has no README.md model card (training data, results, usage); write one first")
    api = HfApi()
    repo = api.create_repo(repo_id=repo_id, private=private, exist_ok=True)
    api.upload_folder(repo_id=repo_id, repo_type="model", folder_path=str(folder), allow_patterns=ALLOW,
                      ignore_patterns=["*.tmp", "*.log"], commit_message=f"Upload GET policy from {folder.name}")
    return str(getattr(repo, "url", None) or f"https://huggingface.co/{repo_id}")


def average_policies(checkpoints: list[str | Path], out: str | Path) -> Path:
    """The uniform average of the weights of several checkpoints of one training run (stochastic weight
    averaging over saved checkpoints): ``out`` gets the mean ``model.safetensors`` and the last
    checkpoint's config and processors (one run shares its normalisation statistics).

    Args:
        checkpoints: ``pretrained_model`` folders of one run, at least 2 (e.g. its last few checkpoints).
        out: the new ``pretrained_model`` folder (created; an existing one is replaced).

    Returns:
        ``out``, which loads like any GET checkpoint.

    Raises:
        LerobotGetError: fewer than 2 checkpoints, one that does not load, or checkpoints of different
            models (other ``config.json`` or other weight names and shapes).
    """
    import shutil

    import torch
    from safetensors import SafetensorError
    from safetensors.torch import load_file, save_file

    folders = [Path(c) for c in checkpoints]
    if len(folders) < 2:
        raise LerobotGetError(f"averaging needs at least 2 checkpoints, got {len(folders)}")
    configs = [json.loads((f / "config.json").read_text()) if (f / "config.json").is_file() else None for f in folders]
    other = [str(f) for f, c in zip(folders, configs, strict=True) if c != configs[-1]]
    if other:
        raise LerobotGetError(f"checkpoints {other} are of another model than {folders[-1]} (config.json differs)")
    load_policy(folders[-1])  # a GET checkpoint that loads (one-line error otherwise); the others share its config
    weights = []
    for folder in folders:
        try:
            weights.append(load_file(folder / "model.safetensors"))
        except (OSError, SafetensorError) as e:
            raise LerobotGetError(f"GET checkpoint {folder}: model.safetensors is missing or damaged ({e})") from None
    shapes = {k: v.shape for k, v in weights[-1].items()}
    other = [str(f) for f, w in zip(folders, weights, strict=True) if {k: v.shape for k, v in w.items()} != shapes]
    if other:
        raise LerobotGetError(f"checkpoints {other} hold other weights than {folders[-1]} (names or shapes differ)")
    mean = {k: torch.stack([w[k].double() for w in weights]).mean(0).to(v.dtype) if v.is_floating_point() else v
            for k, v in weights[-1].items()}
    out = Path(out)
    staging = out.with_name(out.name + ".tmp")
    shutil.rmtree(staging, ignore_errors=True)
    shutil.copytree(folders[-1], staging, ignore=shutil.ignore_patterns("model.safetensors", "README.md"))
    save_file(mean, staging / "model.safetensors")
    (staging / "averaged_from.json").write_text(json.dumps([str(f) for f in folders], indent=1))
    shutil.rmtree(out, ignore_errors=True)
    staging.rename(out)
    return out
