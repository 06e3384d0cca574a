"""A demo dataset's frames in memory as tensors, and history windows gathered for a whole batch at once.

LeRobot serves history through ``observation_delta_indices``: per sample and per key it queries the
Arrow table for the window, 3.7 ms a sample for GET's 6 steps against 0.14 ms for the frame alone
(measured on a 66k-frame demo dataset), so ``lerobot-train`` spent ~80% of each step loading. A demo
frame is 234 bytes, so the whole dataset fits in memory (1M frames ≈ 250 MB): :class:`HistoryWindows`
reads it once through LeRobot's own dataset API, in bulk (Arrow -> numpy), and gathers the windows of
a batch of frame indices with one tensor index, the same windows LeRobot's loader gives: frames
``index + 1 - H .. index``, clamped to the episode, so an episode's first frame repeats at its start.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import torch

from lerobot_get.datasets.embodiments import DemoError
from lerobot_get.datasets.schema import FEATURES

# What a policy reads with history; the rest of the schema (mask, hand code, action) is per frame.
HISTORY_KEYS = ("observation.state", "observation.pd_target", "observation.phase", "observation.hand_index")


def column_array(table, key: str) -> np.ndarray:
    """One column of an Arrow table as a numpy array, in bulk (no per-row Python).

    Args:
        table: a ``pyarrow.Table`` (a LeRobot dataset's ``hf_dataset.data``).
        key: the column, a fixed-width list feature (``observation.state``) or a scalar (``index``).

    Returns:
        (frames, width) for a list column, (frames,) for a scalar one, in the column's dtype.
    """
    column = table.column(key).combine_chunks()
    if pa.types.is_list(column.type) or pa.types.is_fixed_size_list(column.type):
        return column.flatten().to_numpy(zero_copy_only=False).reshape(len(column), -1)
    return column.to_numpy(zero_copy_only=False)


class HistoryWindows:
    """Every frame of a dataset as tensors, indexed by LeRobot's absolute frame ``index``.

    Args:
        columns: feature -> (frames, width) tensor, rows in any order.
        index: (frames,) absolute frame index of each row.
        episode_start, episode_end: (frames,) absolute index of the first frame of the row's episode,
            and one past its last.
    """

    def __init__(self, columns: dict[str, torch.Tensor], index: torch.Tensor, episode_start: torch.Tensor,
                 episode_end: torch.Tensor):
        self.columns = columns
        self.row_of = torch.full((int(index.max()) + 1,), -1, dtype=torch.long)
        self.row_of[index] = torch.arange(len(index))
        self.index, self.episode_start, self.episode_end = index, episode_start, episode_end

    @classmethod
    def from_dataset(cls, dataset) -> HistoryWindows:
        """Read a whole dataset into memory, once.

        Args:
            dataset: a ``LeRobotDataset`` of the demo schema (its loaded Arrow table and episode bounds).

        Returns:
            Its :class:`HistoryWindows`: every schema feature as a float32 (frames, width) tensor.

        Raises:
            DemoError: a feature of the demo schema is missing.
        """
        table = dataset.hf_dataset.data
        missing = [k for k in FEATURES if k not in table.column_names]
        if missing:
            raise DemoError(f"{dataset.root}: not a lerobot_get demo dataset, features {missing} are missing")
        columns = {k: torch.from_numpy(np.array(column_array(table, k), dtype=np.float32)) for k in FEATURES}
        index = torch.from_numpy(column_array(table, "index").astype(np.int64))
        episode = column_array(table, "episode_index").astype(np.int64)
        episodes = dataset.meta.episodes
        start = np.asarray(episodes["dataset_from_index"], dtype=np.int64)
        end = np.asarray(episodes["dataset_to_index"], dtype=np.int64)
        order = np.asarray(episodes["episode_index"], dtype=np.int64)
        first, last = np.zeros(order.max() + 1, dtype=np.int64), np.zeros(order.max() + 1, dtype=np.int64)
        first[order], last[order] = start, end
        return cls(columns, index, torch.from_numpy(first[episode]), torch.from_numpy(last[episode]))

    @classmethod
    def from_root(cls, root: str | Path, repo_id: str | None = None) -> HistoryWindows:
        """Read a demo dataset from its folder through LeRobot's ``LeRobotDataset``.

        Args:
            root: the dataset's folder.
            repo_id: its repo id (default ``local/<folder name>``).

        Returns:
            :meth:`from_dataset` of it.
        """
        from lerobot.datasets import LeRobotDataset

        root = Path(root)
        return cls.from_dataset(LeRobotDataset(repo_id or f"local/{root.name}", root=root))

    def __len__(self) -> int:
        return len(self.index)

    @property
    def nbytes(self) -> int:
        """Bytes the feature tensors take in memory (the index tables not counted)."""
        return sum(t.numel() * t.element_size() for t in self.columns.values())

    def rows(self, index: torch.Tensor, history: int) -> torch.Tensor:
        """Which rows make up the history windows ending at some frames.

        Args:
            index: (B,) absolute frame indices (LeRobot's ``index``), any integer dtype or shape
                (flattened).
            history: H, the window length in frames.

        Returns:
            (B, H) long row numbers, oldest first: frames ``index + 1 - H .. index``, clamped to the
            frame's episode (its first frame repeats at the start).

        Raises:
            DemoError: an index that is not a frame of this dataset.
        """
        index = index.reshape(-1).long().cpu()
        if index.numel() and (int(index.max()) >= len(self.row_of) or bool((self.row_of[index] < 0).any())):
            raise DemoError(f"frame index {int(index.max())} is not in the dataset "
                            "these history windows were read from")
        row = self.row_of[index]
        start, end = self.episode_start[row], self.episode_end[row]
        wanted = index[:, None] + torch.arange(1 - history, 1)[None]
        return self.row_of[torch.maximum(torch.minimum(wanted, end[:, None] - 1), start[:, None])]

    def windows(self, index: torch.Tensor, history: int, keys=HISTORY_KEYS) -> dict[str, torch.Tensor]:
        """History windows of some features.

        Args:
            index: (B,) absolute frame indices.
            history: H, the window length in frames.
            keys: the features to gather (default the ones a policy reads with history).

        Returns:
            key -> (B, H, width) float32, oldest frame first.
        """
        rows = self.rows(index, history)
        return {k: self.columns[k][rows] for k in keys}

    def batch(self, index: torch.Tensor, history: int) -> dict[str, torch.Tensor]:
        """A training batch as LeRobot's loader with ``observation_delta_indices`` gives it: windows
        for the history keys, single frames for the rest.

        Args:
            index: (B,) absolute frame indices.
            history: H, the window length in frames.

        Returns:
            ``HISTORY_KEYS`` -> (B, H, width) float32; the other schema features (joint mask, action)
            -> (B, width) float32 at the frame itself; ``index`` -> (B,) long.
        """
        index = index.reshape(-1).long()
        rows = self.rows(index, history)  # (B, H); a window ends at its own frame
        return ({k: v[rows[:, -1]] for k, v in self.columns.items() if k not in HISTORY_KEYS}
                | {k: self.columns[k][rows] for k in HISTORY_KEYS} | {"index": index})

    def sample(self, batch_size: int, history: int, generator: torch.Generator) -> dict[str, torch.Tensor]:
        """A batch of frames drawn uniformly with replacement (the experiments' sampler).

        Args:
            batch_size: B, frames to draw.
            history: H, the window length in frames.
            generator: the torch generator to draw with (seeded by the caller).

        Returns:
            :meth:`batch` of the drawn frames.
        """
        pick = torch.randint(len(self.index), (batch_size,), generator=generator)
        return self.batch(self.index[pick], history)
