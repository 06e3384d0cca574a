"""GET-Zero's 633 LEAP hand ids, built by rule from the base description, and their splits."""

from __future__ import annotations

import functools
import itertools
from collections.abc import Iterable

import yaml

from lerobot_get.errors import HandError
from lerobot_get.hands.assembly import assemble
from lerobot_get.hands.base import LONG, base_hand
from lerobot_get.hands.spec import Hand
from lerobot_get.paths import HAND_CONFIGS

MAIN_FINGERS = ("index", "middle", "ring")
SPLITS = ("train", "new_graph", "new_geo", "new_graph_geo")
N_GRAPH_VARIANTS = 236
LAST_ID = 633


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
def _splits_file() -> dict:
    return yaml.safe_load((HAND_CONFIGS / "splits.yaml").read_text())


@functools.cache
def _splits() -> dict[str, tuple[str, ...]]:
    return {k: tuple(str(v) for v in _splits_file()[k]) for k in (*SPLITS, "validation")}


@functools.cache
def more_graphs() -> tuple[str, ...]:
    """Graph variants no GET-Zero split names, drawn for training beyond the paper's train hands
    (``more_graphs`` in hand_configs/splits.yaml; :func:`hand_split` still says None for them).

    Returns:
        Zero-padded ids, in the file's (drawing) order.
    """
    ids = tuple(str(h) for h in _splits_file()["more_graphs"])
    named = [h for h in ids if hand_split(h) is not None or not 1 <= int(h) <= N_GRAPH_VARIANTS]
    if named:
        raise HandError(f"splits.yaml: more_graphs {named} are in a GET-Zero split or are no graph variant")
    return ids


def all_ids() -> list[str]:
    """Every GET-Zero hand id.

    Returns:
        ``["001", ..., "633"]``, zero-padded, in id order (user hands not included).
    """
    return [f"{i:03d}" for i in range(1, LAST_ID + 1)]


def split_ids(split: str) -> list[str]:
    """The hand ids of one of GET-Zero's splits (hand_configs/splits.yaml), in the file's order.

    Args:
        split: ``train``, ``new_graph``, ``new_geo`` or ``new_graph_geo``.

    Returns:
        Zero-padded hand ids.

    Raises:
        HandError: an unknown split.
    """
    if split not in SPLITS:
        raise HandError(f"unknown split {split!r} (choose from {', '.join(SPLITS)})")
    return list(_splits()[split])


@functools.cache
def _split_set_rules() -> dict[str, dict[str, str]]:
    raw = _splits_file()["split_sets"]
    return {name: {split: str(rules[split]) for split in (*SPLITS, "validation")} for name, rules in raw.items()}


def split_set_names() -> list[str]:
    """The split sets :func:`split_set` knows.

    Returns:
        Their names, in hand_configs/splits.yaml's order (e.g. ``paper``, ``cpu_scale``).
    """
    return list(_split_set_rules())


def split_set(name: str, expert_hands: Iterable[str] = ()) -> dict[str, list[str]]:
    """The four splits of a named split set (``split_sets`` in hand_configs/splits.yaml).

    Args:
        name: e.g. ``paper`` or ``cpu_scale``.
        expert_hands: ids of the hands that have a shipped expert meeting the bar (the ``train with
            expert`` rule keeps the paper's train hands among them, in the paper's order; ``train and
            more_graphs with expert`` then adds the :func:`more_graphs` hands among them).
    Returns: split -> hand ids, and ``validation`` -> the hands held out of ``train`` for every choice
        (empty where the rule is ``none``); ``extensions of train`` is GET-Zero's random extension of
        each train hand.
    """
    rules = _split_set_rules()
    if name not in rules:
        raise HandError(f"unknown split set {name!r} (choose from {', '.join(rules)})")
    experts, out = set(expert_hands), {}
    validation = {"validation": list(_splits()["validation"]), "none": []}  # scoring a student needs no expert
    if rules[name]["validation"] not in validation:
        raise HandError(f"splits.yaml: split set {name!r} has an unknown validation rule {rules[name]['validation']!r}")
    held_out = validation[rules[name]["validation"]]
    for split in SPLITS:  # train first: the other rules derive from it
        rule = rules[name][split]
        if rule in SPLITS:
            out[split] = list(_splits()[rule])
        elif rule in ("train with expert", "train and more_graphs with expert"):
            pool = _splits()["train"] + (more_graphs() if rule == "train and more_graphs with expert" else ())
            out[split] = [h for h in pool if h in experts and h not in held_out]
        elif rule == "extensions of train":
            base_of = {ext: base for ext, (base, _) in _random_extensions().items() if base in _splits()["train"]}
            out[split] = [ext for h in out["train"] for ext, base in base_of.items() if base == h]
        else:
            raise HandError(f"splits.yaml: split set {name!r} has an unknown rule {rule!r} for {split}")
    if not out["train"]:
        raise HandError(f"split set {name!r} has no train hands (none of the paper's train hands has an expert)")
    return out | {"validation": held_out}


def hand_split(hand_id: str) -> str | None:
    """The split a GET-Zero hand belongs to.

    Args:
        hand_id: a zero-padded id.

    Returns:
        ``train``, ``new_graph``, ``new_geo`` or ``new_graph_geo`` (a validation hand is a train-split hand),
        or None for a hand in no split (most of the family, and user hands).
    """
    for split, ids in _splits().items():
        if hand_id in ids:
            return split
    return None


def describe(hand_id: str) -> str:
    """One line on what a GET-Zero hand is: a graph variant or whose link extensions.

    Args:
        hand_id: a zero-padded id, 001-633.

    Returns:
        ``"graph variant of LEAP v1"`` or ``"1.5 cm link extensions of hand <base id>"``.
    """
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
