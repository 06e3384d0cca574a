"""Any hand by what names it: a GET-Zero id (001-633) or a user-added hand's name (the code it travels as:
:mod:`lerobot_get.hands.codes`)."""

from __future__ import annotations

from lerobot_get.errors import HandError
from lerobot_get.hands.family import LAST_ID, _family_hand
from lerobot_get.hands.spec import Hand


def get_hand(hand_id: str | int) -> Hand:
    """A GET-Zero hand by id ("1", "001", 1) or a user-added hand by name.

    Args:
        hand_id: a GET-Zero id 1-633 (str or int, zero-padded or not) or a user hand's name.

    Returns:
        The :class:`Hand`, built by rule (family) or read from ``$LEROBOT_GET_HOME/hands/<name>/``.

    Raises:
        HandError: an id outside 001-633, or no readable user hand of that name.
    """
    key = str(hand_id).strip()
    if key.isdigit():
        if not 1 <= int(key) <= LAST_ID:
            raise HandError(f"unknown hand id {key!r}: GET-Zero ids run from 001 to {LAST_ID}")
        return _family_hand(f"{int(key):03d}")
    from lerobot_get.hands.user import load_user_hand  # user.py pulls in trimesh: only when a name is asked

    return load_user_hand(key)
