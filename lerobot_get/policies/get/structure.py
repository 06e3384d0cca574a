"""Per-hand constants GET needs, in the 16 motor-id slots, computed once per hand and gathered by code.

A batch names its hands by ``observation.hand_index`` (:func:`lerobot_get.hands.hand_code`);
:class:`HandBank` turns codes into rows of stacked tensors: joint mask, joint limits, the graph
matrices (SPD, parent / child distance), fixed token features (origin xyz + rpy), the DFS position,
and what forward kinematics needs (parent slot, origin transform, axis). :func:`tokens` makes GET's
input tokens from those rows, :class:`GraphAttentionBias` the attention masks from the graph matrices.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor, nn

from lerobot_get.conventions import SLOTS, slot_index
from lerobot_get.hands import Hand, HandError, get_hand, hand_code, hand_codes
from lerobot_get.hands.base import MOTOR_IDS
from lerobot_get.hands.family import LAST_ID
from lerobot_get.hands.graph import embodiment_graph, joint_features
from lerobot_get.hands.kinematics import rpy_matrix

PALM = SLOTS  # the parent "slot" of palm-mounted joints
FIXED_FEATURES = 6  # joint origin xyz + rpy w.r.t. the parent link


def hand_tensors(hand: Hand) -> dict[str, torch.Tensor]:
    """Slot-indexed tensors of one hand; absent slots are zero (SPD -1, parent slot = PALM).

    Args:
        hand: the hand.

    Returns:
        Per slot (N = 16): ``mask`` (N,) bool; ``spd``, ``parent_distance``, ``child_distance`` (N, N) int;
        ``lower``, ``upper`` (N,) joint limits (rad; 0 and 1 where absent); ``features`` (N, 6) origin xyz (m)
        and rpy (rad); ``dfs_position`` (N,) int; ``parent_slot`` (N,) int (PALM for palm-mounted joints);
        ``origin_rot`` (N, 3, 3), ``origin_pos`` (N, 3) m, ``axis`` (N, 3) unit; ``depth`` (N,) int.
    """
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

    Args:
        extra_hands: ``{hand id: hand.json dict}`` of non-family hands (``GETConfig.hands``).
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
        """Append ``hand``'s :func:`hand_tensors` as a row of every table (a hand already in is skipped)."""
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
        """The hands' rows for a batch of hand codes.

        Args:
            codes: (B,) hand codes (float or int; rounded).

        Returns:
            :func:`hand_tensors`'s keys, each stacked (B, ...), on the module's device.

        Raises:
            HandError: a code that names no known hand.
        """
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
    """Forward kinematics of a batch of hands: each present joint's frame origin in the palm frame.

    Every slot is updated from its parent's frame once per chain level, so after max-depth + 1
    sweeps each frame is exact, for any mix of hands in the batch.

    Args:
        rows: :meth:`HandBank.forward`'s rows for the B hands.
        q: (B, 16) joint angles, rad.

    Returns:
        (B, 16, 3) joint positions, m, zero on absent joints.
    """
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


def tokens(rows: dict[str, Tensor], state: Tensor, pd_target: Tensor, phase: Tensor) -> Tensor:
    """GET-Zero's tokens, one per motor-id slot.

    Args:
        rows: :meth:`HandBank.forward`'s rows for the B hands.
        state: (B, H, 16) joint angles, rad, the last H frames.
        pd_target: (B, H, 16) PD targets, rad.
        phase: (B, H, 2) sin and cos of the 2 s clock.

    Returns:
        (B, 16, 4H + 6) tokens: [phase sin (H), phase cos (H), joint angle normalised to [-1, 1] by the
        limits (H), PD target in rad (H), origin xyz (m) + rpy (rad)]; angle and target are 0 on absent joints.
    """
    mask = rows["mask"][:, None]
    span = (rows["upper"] - rows["lower"])[:, None]
    q = torch.where(mask, 2 * (state - rows["lower"][:, None]) / span - 1, 0.0)
    target = torch.where(mask, pd_target, 0.0)
    b, h = state.shape[:2]
    sin, cos = (phase[..., i][:, :, None].expand(b, h, SLOTS) for i in (0, 1))
    variable = torch.cat([sin, cos, q, target], 1).transpose(1, 2)  # (B, 16, 4H), feature-major per token
    return torch.cat([variable, rows["features"]], -1)


class GraphAttentionBias(nn.Module):
    """(B, N, N) structure matrices -> one float attention mask per layer, heads-major (heads|1, B, N|1, N).

    Tables have one column per (layer, head); index 0 is padding (no bias): SPD is shifted by one
    (0 = padding, 1 = self), parent / child distance 0 means "not an ancestor / descendant".
    Padded keys get -inf so they never change a real token's output. Heads come first so that a
    layer's (heads * B) attention matrices are one batch of views (EncoderLayer).

    Args:
        n_layers, n_heads: the encoder's layers and heads per layer (one bias column each).
        spatial: learn a bias per shortest-path distance (SE).
        parent_child: learn a bias per parent and per child distance (PE).
        init_std: std of the tables' initial normal weights.
    """

    def __init__(self, n_layers: int, n_heads: int, spatial: bool, parent_child: bool, init_std: float):
        super().__init__()
        self.n_layers, self.n_heads = n_layers, n_heads
        width = n_layers * n_heads

        def table(rows: int) -> nn.Embedding:
            emb = nn.Embedding(rows, width, padding_idx=0)
            nn.init.normal_(emb.weight, std=init_std)
            with torch.no_grad():
                emb.weight[0].zero_()
            return emb

        self.spd = table(SLOTS + 1) if spatial else None
        self.parent = table(SLOTS) if parent_child else None
        self.child = table(SLOTS) if parent_child else None

    def forward(self, spd: Tensor, parent_distance: Tensor, child_distance: Tensor, key_mask: Tensor) -> list[Tensor]:
        """The float attention masks of a batch of hands.

        Args:
            spd: (B, N, N) int shortest-path distances between joints, -1 where either is absent.
            parent_distance, child_distance: (B, N, N) int hops to an ancestor / descendant, 0 if none.
            key_mask: (B, N) bool, the joints each hand has.

        Returns:
            ``n_layers`` float32 masks (heads, B, N, N) of bias + padding (-inf on absent keys), or
            (1, B, 1, N) padding alone when neither bias is learned.
        """
        # A batch holds few distinct hands (<= 44 train hands in 256 samples): look the tables up once
        # per hand and index the result, which also makes the backward pass a small index_add.
        structure = torch.cat([spd.flatten(1), parent_distance.flatten(1), child_distance.flatten(1),
                               key_mask.long()], 1)
        hands, inverse = torch.unique(structure, dim=0, return_inverse=True)
        first = torch.full((len(hands),), len(inverse), device=inverse.device).scatter_reduce(
            0, inverse, torch.arange(len(inverse), device=inverse.device), "amin")
        spd, parent_distance, child_distance, key_mask = (
            t[first] for t in (spd, parent_distance, child_distance, key_mask))
        u, n = key_mask.shape
        padding = torch.zeros(1, u, 1, n, dtype=torch.float32, device=key_mask.device).masked_fill(
            ~key_mask[None, :, None], float("-inf"))
        if self.spd is None and self.parent is None:
            return [padding.index_select(1, inverse)] * self.n_layers
        bias = 0
        if self.spd is not None:
            bias = bias + self.spd((spd + 1).clamp(min=0))
        if self.parent is not None:
            bias = bias + self.parent(parent_distance) + self.child(child_distance)
        bias = bias.view(u, n, n, self.n_layers, self.n_heads).permute(3, 4, 0, 1, 2)  # (L, H, U, N, N)
        return [layer.index_select(1, inverse) for layer in (bias + padding).unbind(0)]
