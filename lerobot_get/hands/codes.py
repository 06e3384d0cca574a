"""The number a hand travels as in observations and datasets (``observation.hand_index``), below every
other hands module (the user-hand checks and the registry both need it)."""

from __future__ import annotations

import zlib

from lerobot_get.errors import HandError

USER_CODE_BASE = 1000  # user hands travel as 1000 + a hash of their name: never a GET-Zero id


def hand_code(hand_id: str) -> int:
    """The number a hand travels as in observations and datasets (``observation.hand_index``).

    A GET-Zero hand is its id (``"139"`` -> 139); a user hand is 1000 + a stable hash of its name below
    10^6, so the code is the same on every machine and exact in float32. A policy maps the code back
    to a hand through the family or the hand descriptions a dataset carries.

    Args:
        hand_id: a zero-padded GET-Zero id (``"139"``) or a user hand's name.

    Returns:
        The code, an int: 1-633 for the family, 1000-1,000,999 for user hands.
    """
    if hand_id.isdigit():
        return int(hand_id)
    return USER_CODE_BASE + zlib.crc32(hand_id.encode()) % 1_000_000


def hand_codes(hand_ids) -> dict[int, str]:
    """``{hand_code(id): id}`` for these hand ids, or a HandError naming two that share a code.

    A user hand's code is a hash of its name, so two names can collide (``h310`` and ``h1427`` both
    travel as 782159): a dataset or a policy's hand bank holding both could not tell their frames
    apart, so every place that maps codes back to hands goes through here.

    Args:
        hand_ids: an iterable of hand ids or names (a repeated id is fine).

    Returns:
        code -> hand id, one entry per distinct hand.
    """
    codes: dict[int, str] = {}
    for hand_id in hand_ids:
        code = hand_code(str(hand_id))
        if code in codes and codes[code] != hand_id:
            raise HandError(f"hands {codes[code]!r} and {hand_id!r} share hand code {code} "
                            "(observation.hand_index): rename one (`lerobot-get hand add --name`)")
        codes[code] = str(hand_id)
    return codes
