"""The hands stage's error: :class:`lerobot_get.errors.HandError` (kept importable from here)."""

from lerobot_get.errors import HandError

__all__ = ["HandError"]
