"""What the stage modules of the CLI share."""

from __future__ import annotations

import contextlib

from lerobot_get.errors import LerobotGetError
from lerobot_get.hands import all_ids, get_hand


def hand_ids(ids: list[str]) -> list[str]:
    if ids == ["all"]:
        return all_ids()
    return [get_hand(i).id for i in ids]


@contextlib.contextmanager
def config_errors():
    """A config's ``ValueError`` (its ``__post_init__`` names the bad flag) -> the CLI's one-line error.

    The package's own errors pass unchanged (they are ValueErrors too, and already one line)."""
    try:
        yield
    except LerobotGetError:
        raise
    except ValueError as e:
        raise LerobotGetError(str(e)) from None
