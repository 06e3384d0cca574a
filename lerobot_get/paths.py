"""Where the package finds its shipped data and keeps the user's own files."""

import os
from pathlib import Path

HAND_CONFIGS = Path(__file__).resolve().parent.parent / "hand_configs"
# policy.pt + manifest.json per hand
SHIPPED_EXPERTS = Path(__file__).resolve().parent.parent / "checkpoints" / "experts"


def user_home() -> Path:
    """Root for user-added hands and caches (``$LEROBOT_GET_HOME``, default ``~/.cache/lerobot_get``)."""
    return Path(os.environ.get("LEROBOT_GET_HOME", Path.home() / ".cache" / "lerobot_get"))
