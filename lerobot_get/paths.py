"""Where the package finds its shipped data and keeps the user's own files: the one place that decides.

- Package data (hand descriptions, split sets, the model-card template) is read with
  :mod:`importlib.resources`, so it is found the same way in a checkout and in an installed wheel.
- Shipped checkpoints (the per-hand experts, the trained GET policies) are too large for the wheel:
  they are read from the checkout's ``checkpoints/`` when there is one, else from the local Hugging
  Face Hub cache (fill it once with ``hf download REPO_ID``; nothing is downloaded at import).
"""

from __future__ import annotations

import os
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

PACKAGE_DATA: Traversable = files("lerobot_get")
HAND_CONFIGS: Traversable = PACKAGE_DATA / "hand_configs"
MODEL_CARD: Traversable = PACKAGE_DATA / "model_card.md"

# The repository root when the package runs from a checkout (absent in an installed wheel).
CHECKOUT = Path(__file__).resolve().parent.parent
# Hub model repos holding what a checkout keeps under checkpoints/ (same layout: <hand>/policy.pt ...).
EXPERTS_REPO_ID = "lerobot-get/leap-hand-experts"


def hub_snapshot(repo_id: str, repo_type: str = "model") -> Path | None:
    """The local Hub cache's snapshot of ``repo_id`` (its newest cached revision), or None when not cached.

    Never touches the network: a download is the user's ``hf download`` (or LeRobot's own loading of a
    ``--policy.path=REPO_ID``), so importing the package stays offline.

    Args:
        repo_id: the Hub repository, ``owner/name``.
        repo_type: ``"model"`` or ``"dataset"``.

    Returns:
        The snapshot folder in the Hub cache, or None when the repository is not cached.
    """
    from huggingface_hub import snapshot_download
    from huggingface_hub.errors import LocalEntryNotFoundError

    try:
        return Path(snapshot_download(repo_id, repo_type=repo_type, local_files_only=True))
    except (LocalEntryNotFoundError, OSError, ValueError):
        return None


def shipped_experts() -> Path:
    """The folder of shipped experts.

    Returns:
        The folder of ``<hand>/policy.pt`` + ``manifest.json``: the checkout's ``checkpoints/experts``
        when present, else the cached snapshot of :data:`EXPERTS_REPO_ID`; where neither exists, the
        checkout path (absent), so a lookup names it as empty.
    """
    local = CHECKOUT / "checkpoints" / "experts"
    if local.is_dir():
        return local
    return hub_snapshot(EXPERTS_REPO_ID) or local


def pretrained(spec: str | os.PathLike) -> str:
    """A LeRobot ``pretrained_model`` folder, or a Hub repo id -> what ``from_pretrained`` takes.

    A local folder must hold ``config.json``; anything else that is not a path on disk is taken as a Hub
    repo id (``owner/name``), which ``from_pretrained`` reads from the Hub, or from the local cache only
    when ``HF_HUB_OFFLINE=1``.

    Args:
        spec: a folder path or a Hub repo id.

    Returns:
        The folder path or the repo id, as a string.

    Raises:
        ValueError: a folder without ``config.json``, or neither a folder nor an ``owner/name`` id.
    """
    path = Path(spec)
    if path.exists():
        if not (path / "config.json").is_file():
            raise ValueError(f"{path} is not a LeRobot checkpoint folder (no config.json)")
        return str(path)
    parts = str(spec).split("/")
    if len(parts) != 2 or not all(parts) or str(spec).startswith((".", "~")):
        raise ValueError(f"{spec} is neither a checkpoint folder on disk nor a Hub repo id (owner/name)")
    return str(spec)


def __getattr__(name: str):
    # SHIPPED_EXPERTS is resolved on first use (a Hub cache look-up), not when paths is imported.
    if name == "SHIPPED_EXPERTS":
        return shipped_experts()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def user_home() -> Path:
    """Where the user's own files live: added hands (``hands/``) and grasp caches.

    Returns:
        ``$LEROBOT_GET_HOME``, default ``~/.cache/lerobot_get`` (not created here).
    """
    return Path(os.environ.get("LEROBOT_GET_HOME", Path.home() / ".cache" / "lerobot_get"))
