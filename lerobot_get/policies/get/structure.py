"""Per-hand constants GET needs, in the 16 motor-id slots, computed once per hand and gathered by code.

A batch names its hands by ``observation.hand_index`` (:func:`lerobot_get.hands.hand_code`);
:class:`HandBank` turns codes into rows of stacked tensors: joint mask, joint limits, the graph
matrices (SPD, parent / child distance), fixed token features (origin xyz + rpy), the DFS position,
and what forward kinematics needs (parent slot, origin transform, axis).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from lerobot_get.conventions import SLOTS, slot_index
from lerobot_get.hands import Hand, HandError, get_hand, hand_code, hand_codes
from lerobot_get.hands.base import MOTOR_IDS
from lerobot_get.hands.family import LAST_ID
from lerobot_get.hands.graph import embodiment_graph, joint_features
from lerobot_get.hands.kinematics import rpy_matrix

PALM = SLOTS  # the parent "slot" of palm-mounted joints


def hand_tensors(hand: Hand) -> dict[str, torch.Tensor]:
    """Slot-indexed tensors of one hand; absent slots are zero (SPD -1, parent slot = PALM)."""
    slots = slot_index(hand)
    graph = embodiment_graph(hand)
    n = SLOTS
    mask = np.zeros(n, dtype=bool)
    mask[slots] = True
    spd = np.full((n, n), -1, dtype=np.int64)
    parent = np.zeros((n, n), dtype=np.int64)
    spd[np.ix_(slots, slots)] = graph.spd
    parent[np.ix_(slots, slots)] = graph.parent_distance
    lower, upper = np.zeros(n), np.ones(n)
    lower[slots], upper[slots] = hand.lower, hand.upper
    features = np.zeros((n, 6))
    features[slots] = joint_features(hand)
    dfs = np.zeros(n, dtype=np.int64)
    for position, name in enumerate(hand.dfs_order):
        dfs[MOTOR_IDS.index(name)] = position
    parent_slot = np.full(n, PALM, dtype=np.int64)
    origin_rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    origin_pos, axis = np.zeros((n, 3)), np.zeros((n, 3))
    depth = np.zeros(n, dtype=np.int64)
    for name in hand.dfs_order:  # parents before children
        joint, slot = hand.joint(name), MOTOR_IDS.index(name)
        up = hand.parent_joint(name)
        if up is not None:
            parent_slot[slot] = MOTOR_IDS.index(up)
            depth[slot] = depth[parent_slot[slot]] + 1
        origin_rot[slot], origin_pos[slot], axis[slot] = rpy_matrix(joint.origin_rpy), joint.origin_xyz, joint.axis

    def as_float(a):
        return torch.tensor(a, dtype=torch.float32)

    return {"mask": torch.tensor(mask), "spd": torch.tensor(spd), "parent_distance": torch.tensor(parent),
            "child_distance": torch.tensor(parent.T.copy()), "lower": as_float(lower), "upper": as_float(upper),
            "features": as_float(features), "dfs_position": torch.tensor(dfs), "parent_slot": torch.tensor(parent_slot),
            "origin_rot": as_float(origin_rot), "origin_pos": as_float(origin_pos), "axis": as_float(axis),
            "depth": torch.tensor(depth)}


class HandBank(nn.Module):
    """Hand code -> slot tensors, built on first sight of a code and kept on the module's device.

    Family hands resolve by id; other hands (user hands) from ``extra_hands`` (spec dicts, e.g. the
    training dataset's) or the local registry of ``lerobot-get hand add``.
    """

    def __init__(self, extra_hands: dict[str, dict] | None = None):
        super().__init__()
        extra_hands = extra_hands or {}
        self.extra_hands = {code: (i, extra_hands[i]) for code, i in hand_codes(extra_hands).items()}  # no clash
        self.rows: dict[int, int] = {}
        self.tables: dict[str, torch.Tensor] = {}
        self.register_buffer("_device_anchor", torch.zeros(0), persistent=False)

    def _resolve(self, code: int) -> Hand:
        if code in self.extra_hands:
            hand_id, spec = self.extra_hands[code]
            return Hand.from_dict(spec, hand_id)
        if 1 <= code <= LAST_ID:
            return get_hand(str(code))
        from lerobot_get.hands.user import user_hand_names

        for name in user_hand_names():
            if hand_code(name) == code:
                return get_hand(name)
        raise HandError(f"observation.hand_index {code} names no known hand: not a GET-Zero id (1-633), not a hand "
                        f"in this policy's config, not a user hand here (add it with `lerobot-get hand add`)")

    def add(self, hand: Hand) -> None:
        code = hand_code(hand.id)
        if code in self.rows:
            return
        row = hand_tensors(hand)
        device = self._device_anchor.device
        for key, value in row.items():
            value = value.to(device)[None]
            self.tables[key] = value if key not in self.tables else torch.cat([self.tables[key].to(device), value])
        self.rows[code] = len(self.rows)

    def forward(self, codes: torch.Tensor) -> dict[str, torch.Tensor]:
        """Rows (B, ...) for a (B,) tensor of hand codes."""
        codes_list = codes.round().long().tolist()
        for code in set(codes_list):
            if code not in self.rows:
                self.add(self._resolve(code))
        device = self._device_anchor.device
        if self.tables["mask"].device != device:
            self.tables = {key: table.to(device) for key, table in self.tables.items()}
        index = torch.tensor([self.rows[c] for c in codes_list], device=device)
        return {key: table.index_select(0, index) for key, table in self.tables.items()}


def _axis_rotation(axis: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
    """Rodrigues, batched: (..., 3) unit axes, (...) angles -> (..., 3, 3)."""
    x, y, z = axis.unbind(-1)
    zero = torch.zeros_like(x)
    k = torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], -1).reshape(*axis.shape[:-1], 3, 3)
    s, c = torch.sin(q)[..., None, None], torch.cos(q)[..., None, None]
    eye = torch.eye(3, dtype=axis.dtype, device=axis.device)
    return eye + s * k + (1 - c) * (k @ k)


def joint_positions(rows: dict[str, torch.Tensor], q: torch.Tensor) -> torch.Tensor:
    """(B, 16, 3): each present joint's frame origin in the palm frame (m) for angles q (B, 16, rad).

    Every slot is updated from its parent's frame once per chain level, so after max-depth + 1
    sweeps each frame is exact, for any mix of hands in the batch."""
    b = q.shape[0]
    local_rot = rows["origin_rot"] @ _axis_rotation(rows["axis"], q)
    rot = torch.eye(3, dtype=q.dtype, device=q.device).expand(b, SLOTS + 1, 3, 3).clone()
    pos = torch.zeros(b, SLOTS + 1, 3, dtype=q.dtype, device=q.device)
    parent = rows["parent_slot"]

    def gather(t):  # each slot's parent's row of t (b, SLOTS + 1, ...)
        return t.gather(1, parent.view(b, SLOTS, *([1] * (t.dim() - 2))).expand(-1, -1, *t.shape[2:]))

    for _ in range(int(rows["depth"].max()) + 1):
        parent_rot, parent_pos = gather(rot), gather(pos)
        new_pos = parent_pos + (parent_rot @ rows["origin_pos"][..., None])[..., 0]
        new_rot = parent_rot @ local_rot
        rot = torch.cat([new_rot, rot[:, SLOTS:]], 1)
        pos = torch.cat([new_pos, pos[:, SLOTS:]], 1)
    return pos[:, :SLOTS] * rows["mask"][..., None]
