"""``lerobot-get experiment teachers``: how alike the experts' gaits are, from their demonstrations.

Each expert's gait is its mean action per joint slot at each phase of the 2 s clock (``PHASE_BINS``
bins), centred per slot, so a gait is the phase-locked part of the action, not its offset. Two hands are
compared on the slots (motor ids) both have: the correlation of their gaits over (bins x shared slots).
The ceiling is each hand against itself: its episodes split in two halves (even / odd episodes), the
two halves' gaits correlated the same way. If across-hand correlations sit far below the within-hand
ones, the experts walk differently and a student has to infer each hand's gait from its graph alone.
Hands are also grouped by lineage: the from-scratch expert their warm starts (``--warm-start``) lead
back to, since a warm-started expert may keep its source's gait.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lerobot_get.datasets.embodiments import check_dataset
from lerobot_get.files import write_atomic

PHASE_BINS = 20


def _frames(root: Path) -> dict[str, np.ndarray]:
    """The columns a gait needs, every frame, in bulk from the dataset's parquet files."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from lerobot_get.datasets.history import column_array

    columns = ["action", "observation.phase", "observation.joint_mask", "episode_index"]
    table = pa.concat_tables(pq.read_table(p, columns=columns) for p in sorted((root / "data").rglob("*.parquet")))
    return {key: column_array(table, key) for key in columns}


def gaits(frames: dict[str, np.ndarray], episodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centred mean action (PHASE_BINS, 16) of the frames of ``episodes``, and the slots present (16,) bool.

    Args:
        frames: the dataset's columns (``action`` (N, 16), ``observation.phase`` (N, 2) sin/cos,
            ``observation.joint_mask`` (N, 16), ``episode_index`` (N,)).
    """
    rows = np.isin(frames["episode_index"], episodes)
    sin, cos = frames["observation.phase"][rows].T
    bins = ((np.arctan2(sin, cos) + np.pi) / (2 * np.pi) * PHASE_BINS).astype(int) % PHASE_BINS
    action = frames["action"][rows]
    mean = np.stack([action[bins == b].mean(0) for b in range(PHASE_BINS)])
    return mean - mean.mean(0), frames["observation.joint_mask"][rows][0] > 0.5


def gait_correlation(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    """Pearson correlation of two gaits over (bins x the slots both hands have)."""
    shared = a[1] & b[1]
    x, y = a[0][:, shared].ravel(), b[0][:, shared].ravel()
    return float(np.corrcoef(x, y)[0, 1])


def lineage(experts: list[dict]) -> dict[str, str]:
    """hand -> the from-scratch expert its chain of warm starts leads back to (``list_experts`` rows)."""
    source = {e["hand"]: e["warm_start"] for e in experts}

    def root(hand: str, seen: frozenset = frozenset()) -> str:
        parent = source.get(hand)
        return hand if parent is None or parent == hand or hand in seen else root(parent, seen | {hand})

    return {hand: root(hand) for hand in source}


def teachers(dataset: str | Path, out: str | Path) -> dict:
    """Gait correlations between every pair of hands of ``dataset`` and each hand's split-half ceiling;
    writes teachers.json and teachers.png (the matrix, the ceiling on its diagonal) in ``out``."""
    root, out = Path(dataset), Path(out)
    embodiments, _ = check_dataset(root)
    frames = _frames(root)
    episode_hands = np.array(embodiments.episodes)
    hands = list(dict.fromkeys(embodiments.episodes))
    whole, ceiling = {}, {}
    for hand in hands:
        episodes = np.flatnonzero(episode_hands == hand)
        whole[hand] = gaits(frames, episodes)
        ceiling[hand] = gait_correlation(gaits(frames, episodes[::2]), gaits(frames, episodes[1::2]))
    matrix = np.array([[ceiling[a] if a == b else gait_correlation(whole[a], whole[b]) for b in hands] for a in hands])
    across = matrix[~np.eye(len(hands), dtype=bool)]
    from lerobot_get.experts.policy import list_experts

    roots = lineage(list_experts())
    pairs = [(i, j) for i in range(len(hands)) for j in range(i + 1, len(hands))]
    same = [matrix[i, j] for i, j in pairs if roots.get(hands[i], hands[i]) == roots.get(hands[j], hands[j])]
    other = [matrix[i, j] for i, j in pairs if roots.get(hands[i], hands[i]) != roots.get(hands[j], hands[j])]
    result = {"dataset": str(root), "hands": hands, "phase_bins": PHASE_BINS,
              "within_hand_split_half": {h: round(v, 3) for h, v in ceiling.items()},
              "across_hands": [[round(float(v), 3) for v in row] for row in matrix],
              "summary": {"within_hand_mean": round(float(np.mean(list(ceiling.values()))), 3),
                          "across_hands_mean": round(float(across.mean()), 3),
                          "across_hands_quartiles": [round(float(q), 3) for q in np.percentile(across, [25, 50, 75])],
                          "same_lineage_mean": round(float(np.mean(same)), 3) if same else None,
                          "same_lineage_pairs": len(same),
                          "other_lineage_mean": round(float(np.mean(other)), 3) if other else None,
                          "other_lineage_pairs": len(other)},
              "lineage": {h: roots.get(h, h) for h in hands},
              "command": f"lerobot-get experiment teachers --dataset {root} --out {out}"}
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "teachers.json", json.dumps(result, indent=1))
    _plot(matrix, hands, out / "teachers.png")
    return result


def _plot(matrix: np.ndarray, hands: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    image = ax.imshow(matrix, vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(len(hands)), hands, rotation=90, fontsize=6)
    ax.set_yticks(range(len(hands)), hands, fontsize=6)
    ax.set_title("experts' gaits: correlation of phase-binned actions on shared joints\n"
                 "(diagonal: each hand's two halves of its own episodes)", fontsize=9)
    fig.colorbar(image, ax=ax, shrink=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
