"""GET-Zero's 633 LEAP hand ids, built by rule from the base description, plus user-added hands."""

from __future__ import annotations

import functools
import itertools
import zlib
from collections.abc import Iterable

import numpy as np
import yaml

from lerobot_get.hands.errors import HandError
from lerobot_get.hands.spec import LONG, Hand, Joint, Link, base_hand
from lerobot_get.hands.validate import hand_from_parts
from lerobot_get.paths import HAND_CONFIGS

MAIN_FINGERS = ("index", "middle", "ring")
SPLITS = ("train", "new_graph", "new_geo", "new_graph_geo")
N_GRAPH_VARIANTS = 236
LAST_ID = 633
USER_CODE_BASE = 1000  # user hands travel as 1000 + a hash of their name: never a GET-Zero id


def assemble(hand_id: str, chains: dict[str, list[str]], extended: set[str], description: str = "") -> Hand:
    """Build a hand from the link kinds each finger keeps and the (suffixed) names of extended links.

    A joint leaving link P is the original joint whose parent is P: it keeps that joint's origin
    xyz (a joint frame is tied to its parent link) and limits; a parent/child pair the full hand
    does not have gets GET-Zero's bridge rpy (and, for the thumb, motor 15's name).
    """
    base = base_hand()
    joints: list[Joint] = []
    links = [Link(base.base_link, base.base_link)]
    unused = set(extended)
    for finger in base.fingers:
        finger_joints, finger_links = finger_chain(finger, chains.get(finger, []), extended)
        joints += finger_joints
        links += finger_links
        unused -= {link.name.removesuffix(LONG) for link in finger_links}
    if unused:
        raise HandError(f"hand {hand_id!r}: extended link(s) {', '.join(sorted(l + LONG for l in unused))} not present in this hand")
    return hand_from_parts(hand_id, joints, links, description)


def finger_chain(finger: str, kinds: list[str], extended: set[str]) -> tuple[list[Joint], list[Link]]:
    """Joints and links of one finger that keeps link ``kinds`` (proximal first) after the palm."""
    base = base_hand()
    cfg = base.fingers[finger]
    originals = {base.joints[name]["parent"]: name for name in cfg.joints}
    joints, links = [], []
    parent_kind, parent_name, parent_long = base.base_link, base.base_link, False
    for kind in kinds:
        stem = kind + cfg.suffix
        long = stem in extended
        child_name = stem + (LONG if long else "")
        original = base.joints[originals[parent_kind]]
        pair = f"{parent_kind}/{kind}"
        if original["child"] == kind:
            name, rpy = originals[parent_kind], tuple(original["rpy"])
        elif pair in base.bridge_rpy:
            name, rpy = base.bridge_name.get(pair, originals[parent_kind]), base.bridge_rpy[pair]
        else:
            raise HandError(f"{finger} finger: links {parent_kind} -> {kind} cannot be joined (no LEAP part connects them)")
        xyz = np.asarray(original["xyz"], dtype=float)
        if parent_long:
            xyz = xyz + base.extension_length * np.asarray(base.kinds[parent_kind].extension_direction)
        joints.append(Joint(name, parent_name, child_name, tuple(float(v) for v in xyz), rpy,
                            base.joint_axis, float(original["lower"]), float(original["upper"])))
        links.append(Link(child_name, kind, long))
        parent_kind, parent_name, parent_long = kind, child_name, long
    return joints, links


@functools.cache
def _graph_variants() -> tuple[dict[str, list[str]], ...]:
    """Ids 001-236 in GET-Zero's loop order: thumb outermost, then index, middle, ring (innermost)."""
    base = base_hand()
    main, thumb = base.chains["main"], base.chains["thumb"]
    out = []
    for t, i, m, r in itertools.product(thumb, main, main, main):
        counts = [len(i), len(m), len(r)]
        fingers_present = 1 + sum(c > 0 for c in counts)  # the thumb is always there
        if fingers_present < 2 or (sum(counts) < 3 and max(counts) < 2):
            continue
        out.append({"index": i, "thumb": t, "middle": m, "ring": r})
    assert len(out) == N_GRAPH_VARIANTS, len(out)
    return tuple(out)


@functools.cache
def _length_variants() -> tuple[frozenset[str], ...]:
    """Ids 237-579: extensions of hand 001, yes/no per (finger, link), at most 2 links per finger."""
    per_finger = ("mcp_joint", "dip", "fingertip")
    suffix = {f: base_hand().fingers[f].suffix for f in MAIN_FINGERS}
    slots = [kind + suffix[f] for f in MAIN_FINGERS for kind in per_finger]
    out = []
    for bits in itertools.product((False, True), repeat=len(slots)):
        if any(sum(bits[3 * k : 3 * k + 3]) > 2 for k in range(3)):
            continue
        out.append(frozenset(s for s, b in zip(slots, bits) if b))
    assert len(out) == 343
    return tuple(out)


@functools.cache
def _random_extensions() -> dict[str, tuple[str, frozenset[str]]]:
    raw = yaml.safe_load((HAND_CONFIGS / "random_extensions.yaml").read_text())
    return {str(k): (str(v["base"]), frozenset(s.removesuffix(LONG) for s in v["extended"])) for k, v in raw.items()}


@functools.cache
def _splits() -> dict[str, tuple[str, ...]]:
    raw = yaml.safe_load((HAND_CONFIGS / "splits.yaml").read_text())
    return {k: tuple(str(v) for v in raw[k]) for k in SPLITS}


def all_ids() -> list[str]:
    return [f"{i:03d}" for i in range(1, LAST_ID + 1)]


def split_ids(split: str) -> list[str]:
    if split not in SPLITS:
        raise HandError(f"unknown split {split!r} (choose from {', '.join(SPLITS)})")
    return list(_splits()[split])


@functools.cache
def _split_set_rules() -> dict[str, dict[str, str]]:
    raw = yaml.safe_load((HAND_CONFIGS / "splits.yaml").read_text())["split_sets"]
    return {name: {split: str(rules[split]) for split in SPLITS} for name, rules in raw.items()}


def split_set_names() -> list[str]:
    return list(_split_set_rules())


def split_set(name: str, expert_hands: Iterable[str] = ()) -> dict[str, list[str]]:
    """The four splits of a named split set (``split_sets`` in hand_configs/splits.yaml).

    Args:
        name: e.g. ``paper`` or ``cpu_scale``.
        expert_hands: ids of the hands that have a shipped expert meeting the bar (the ``train with
            expert`` rule keeps the paper's train hands among them, in the paper's order).
    Returns: split -> hand ids; ``extensions of train`` is GET-Zero's random extension of each train hand.
    """
    rules = _split_set_rules()
    if name not in rules:
        raise HandError(f"unknown split set {name!r} (choose from {', '.join(rules)})")
    experts, out = set(expert_hands), {}
    for split in SPLITS:  # train first: the other rules derive from it
        rule = rules[name][split]
        if rule in SPLITS:
            out[split] = list(_splits()[rule])
        elif rule == "train with expert":
            out[split] = [h for h in _splits()["train"] if h in experts]
        elif rule == "extensions of train":
            base_of = {ext: base for ext, (base, _) in _random_extensions().items() if base in _splits()["train"]}
            out[split] = [ext for h in out["train"] for ext, base in base_of.items() if base == h]
        else:
            raise HandError(f"splits.yaml: split set {name!r} has an unknown rule {rule!r} for {split}")
    if not out["train"]:
        raise HandError(f"split set {name!r} has no train hands (none of the paper's train hands has an expert)")
    return out


def hand_split(hand_id: str) -> str | None:
    for split, ids in _splits().items():
        if hand_id in ids:
            return split
    return None


def describe(hand_id: str) -> str:
    n = int(hand_id)
    if n <= N_GRAPH_VARIANTS:
        return "graph variant of LEAP v1"
    if n < 580:
        return "1.5 cm link extensions of hand 001"
    return f"1.5 cm link extensions of hand {_random_extensions()[hand_id][0]}"


@functools.cache
def _family_hand(hand_id: str) -> Hand:
    n = int(hand_id)
    if n <= N_GRAPH_VARIANTS:
        return assemble(hand_id, _graph_variants()[n - 1], set(), describe(hand_id))
    if n < 580:
        return assemble(hand_id, _graph_variants()[0], set(_length_variants()[n - 237]), describe(hand_id))
    base_id, extended = _random_extensions()[hand_id]
    return assemble(hand_id, _graph_variants()[int(base_id) - 1], set(extended), describe(hand_id))


def get_hand(hand_id: str | int) -> Hand:
    """A GET-Zero hand by id ("1", "001", 1) or a user-added hand by name."""
    key = str(hand_id).strip()
    if key.isdigit():
        if not 1 <= int(key) <= LAST_ID:
            raise HandError(f"unknown hand id {key!r}: GET-Zero ids run from 001 to {LAST_ID}")
        return _family_hand(f"{int(key):03d}")
    from lerobot_get.hands import user

    return user.load_user_hand(key)


def hand_code(hand_id: str) -> int:
    """The number a hand travels as in observations and datasets (``observation.hand_index``).

    A GET-Zero hand is its id (``"139"`` -> 139); a user hand is 1000 + a stable hash of its name below
    10^6, so the code is the same on every machine and exact in float32. A policy maps the code back
    to a hand through the family or the hand descriptions a dataset carries.
    """
    if hand_id.isdigit():
        return int(hand_id)
    return USER_CODE_BASE + zlib.crc32(hand_id.encode()) % 1_000_000
