"""What the stage modules of the CLI share."""

from __future__ import annotations

from lerobot_get.hands import all_ids, get_hand


def hand_ids(ids: list[str]) -> list[str]:
    if ids == ["all"]:
        return all_ids()
    return [get_hand(i).id for i in ids]

