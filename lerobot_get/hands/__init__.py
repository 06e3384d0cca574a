"""The LEAP hand family: variants by GET-Zero id (001-633) or user-added, their graphs and files.

``get_hand(id)`` gives a :class:`Hand` (joints, links, kinematics); ``graph`` builds the embodiment
graph GET attends with; ``kinematics`` is batched forward kinematics; ``urdf`` / ``mjcf`` write the
files; ``user`` validates and registers user-described hands.
"""

from lerobot_get.errors import HandError
from lerobot_get.hands.codes import hand_code, hand_codes
from lerobot_get.hands.family import SPLITS, all_ids, split_ids, split_set, split_set_names
from lerobot_get.hands.registry import get_hand
from lerobot_get.hands.spec import Hand, Joint, Link

__all__ = ["Hand", "HandError", "Joint", "Link", "SPLITS", "all_ids", "get_hand", "hand_code", "hand_codes",
           "split_ids", "split_set", "split_set_names"]
