"""Which hand each episode was recorded on, stored in the dataset itself: ``meta/embodiments.json``.

LeRobot keeps no custom per-episode metadata (``info.json`` drops unknown keys), but it uploads all
of ``meta/`` with ``push_to_hub``. So a demo dataset carries one JSON file::

    {"format": 1,
     "hands": {"001": {"code": 1, "spec": {...Hand.to_dict()...}, "urdf": "<robot ...>"}, ...},
     "episodes": ["001", "001", "139", ...]}          # the hand of episode i, by episode_index

``read_embodiments(root)`` reads and checks it in one call and rebuilds every hand, user hands
included, without this machine knowing them. Each frame also carries the hand's code
(``observation.hand_index``), and :func:`check_dataset` verifies the two agree.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from lerobot_get.datasets.schema import schema_problems
from lerobot_get.errors import DemoError
from lerobot_get.files import write_atomic
from lerobot_get.hands import Hand, HandError, hand_code, hand_codes
from lerobot_get.hands.urdf import urdf_text

EMBODIMENTS_FILE = "meta/embodiments.json"
TASKS_FILE = "meta/tasks.parquet"
FORMAT = 1


@dataclass
class DemoEmbodiments:
    """The hands of a demo dataset (``meta/embodiments.json``): each hand's description and URDF, and the
    hand of every episode.

    Args:
        hands: hand id -> :class:`Hand`, in first-episode order.
        urdf: hand id -> its URDF text (as :func:`~lerobot_get.hands.urdf.urdf_text` wrote it).
        episodes: the hand id of each episode, by ``episode_index``.
    """

    hands: dict[str, Hand]  # hand id -> hand, in first-episode order
    urdf: dict[str, str]    # hand id -> URDF text
    episodes: list[str]     # hand id of each episode, by episode_index

    @classmethod
    def of_episodes(cls, hands: list[Hand]) -> DemoEmbodiments:
        """The embodiments of a dataset whose episodes were recorded on these hands.

        Args:
            hands: the hand of each episode, in episode order (a hand repeats for each of its episodes).

        Returns:
            The :class:`DemoEmbodiments`, each distinct hand once with its URDF.

        Raises:
            DemoError: two of the hands share a hand code.
        """
        by_id = {h.id: h for h in hands}
        _unique_codes(by_id, "the hands collected")
        return cls(by_id, {i: urdf_text(h) for i, h in by_id.items()}, [h.id for h in hands])

    def hand(self, episode_index: int) -> Hand:
        """The hand one episode was recorded on.

        Args:
            episode_index: the episode's LeRobot ``episode_index``.

        Returns:
            Its :class:`Hand`.

        Raises:
            IndexError: no such episode.
        """
        return self.hands[self.episodes[episode_index]]

    def codes(self) -> dict[int, str]:
        """How the frames' ``observation.hand_index`` maps back to hands.

        Returns:
            hand code -> hand id, one entry per hand of the dataset.

        Raises:
            DemoError: two hands share a code.
        """
        return _unique_codes(self.hands, "this dataset")

    def to_json(self) -> dict:
        """The content of ``meta/embodiments.json`` (the module docstring shows its layout).

        Returns:
            ``format``, ``hands`` (id -> ``code``, ``spec`` = ``Hand.to_dict()``, ``urdf``) and ``episodes``.
        """
        return {"format": FORMAT,
                "hands": {i: {"code": hand_code(i), "spec": h.to_dict(), "urdf": self.urdf[i]}
                          for i, h in self.hands.items()},
                "episodes": self.episodes}

    def __add__(self, other: DemoEmbodiments) -> DemoEmbodiments:
        for i, hand in other.hands.items():
            if i in self.hands and self.hands[i].to_dict() != hand.to_dict():
                raise DemoError(f"hand {i!r} is described differently in the datasets being combined")
        _unique_codes({**self.hands, **other.hands}, "the datasets being combined")
        return DemoEmbodiments({**self.hands, **other.hands}, {**self.urdf, **other.urdf},
                               self.episodes + other.episodes)


def _unique_codes(hands, where: str) -> dict[int, str]:
    """hand code -> hand id of ``hands``, or a DemoError naming two that share a code in ``where``."""
    try:
        return hand_codes(hands)
    except HandError as e:
        raise DemoError(f"{where}: {e}") from None


def write_embodiments(root: str | Path, embodiments: DemoEmbodiments) -> Path:
    """Write a dataset's ``meta/embodiments.json`` atomically.

    Args:
        root: the dataset's folder (its ``meta/`` must exist).
        embodiments: the hands and the hand of every episode.

    Returns:
        The path written, ``root/meta/embodiments.json``.
    """
    path = Path(root) / EMBODIMENTS_FILE
    write_atomic(path, json.dumps(embodiments.to_json(), indent=1))
    return path


def read_embodiments(root: str | Path) -> DemoEmbodiments:
    """The hands of a demo dataset, checked (user hands included, on a machine that never saw them).

    Args:
        root: the dataset's local folder (e.g. a Hub snapshot).

    Returns:
        Its :class:`DemoEmbodiments`.

    Raises:
        DemoError: ``meta/embodiments.json`` is missing or invalid, or two hands share a hand code.
    """
    path = Path(root) / EMBODIMENTS_FILE
    if not path.exists():
        raise DemoError(f"{path} is missing: {root} is not a lerobot_get demo dataset "
                        "(made by `lerobot-get demos collect`)")
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise DemoError(f"{path} is not valid JSON: {e}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        found = data.get("format") if isinstance(data, dict) else None
        raise DemoError(f"{path} has format {found!r}, expected {FORMAT}")
    if not isinstance(data.get("hands"), dict) or not isinstance(data.get("episodes"), list):
        raise DemoError(f"{path} needs a 'hands' object and an 'episodes' list")
    hands, urdf = {}, {}
    for hand_id, entry in data["hands"].items():
        try:
            hands[hand_id] = Hand.from_dict(entry["spec"], hand_id)
            urdf[hand_id] = str(entry["urdf"])
        except (HandError, KeyError, TypeError) as e:
            raise DemoError(f"{path}: hand {hand_id!r} cannot be rebuilt: {e}") from None
        if entry.get("code") != hand_code(hand_id):  # its frames carry hand_code(id): another number names another hand
            raise DemoError(f"{path}: hand {hand_id!r} is listed with code {entry.get('code')!r}, but its frames "
                            f"travel as {hand_code(hand_id)}")
    _unique_codes(hands, str(path))
    for index, hand_id in enumerate(data["episodes"]):
        if hand_id not in hands:
            raise DemoError(f"{path}: episode {index} names hand {hand_id!r}, which the file does not describe")
    return DemoEmbodiments(hands, urdf, [str(h) for h in data["episodes"]])


def read_info(root: Path) -> dict:
    """A LeRobot dataset's ``meta/info.json``.

    Args:
        root: the dataset's folder.

    Returns:
        The file's JSON object (``fps``, ``features``, ``total_episodes``, ...).

    Raises:
        DemoError: the file is missing, not JSON, or not a JSON object (one line naming it).
    """
    path = root / "meta" / "info.json"
    if not path.exists():
        raise DemoError(f"{path} is missing: {root} is not a LeRobot dataset")
    try:
        info = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise DemoError(f"{path} is not valid JSON: {e}") from None
    if not isinstance(info, dict):
        raise DemoError(f"{path} must hold a JSON object, got {type(info).__name__}")
    return info


def dataset_fps(root: str | Path) -> int:
    """The frame rate a dataset says it was recorded at.

    Args:
        root: the dataset's folder.

    Returns:
        ``meta/info.json``'s ``fps``, frames per second (20 for the demos).

    Raises:
        DemoError: the file is unreadable, or ``fps`` is not a whole number >= 1.
    """
    root = Path(root)
    fps = read_info(root).get("fps")
    if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1:
        raise DemoError(f"{root / 'meta' / 'info.json'}: fps must be a whole number of frames per second >= 1, "
                        f"got {fps!r}")
    return fps


def _read_parquet(path: Path, columns: list[str] | None = None) -> pa.Table:
    try:
        return pq.read_table(path, columns=columns)
    except (pa.ArrowInvalid, OSError) as e:
        raise DemoError(f"{path} is not a readable parquet file (truncated or corrupt?): "
                        f"{str(e).splitlines()[0]}") from None


def _task_indices(root: Path) -> np.ndarray:
    """The task indices ``meta/tasks.parquet`` lists (every frame's ``task_index`` must be one)."""
    path = root / TASKS_FILE
    if not path.exists():
        raise DemoError(f"{path} is missing: {root} is not a complete LeRobot dataset")
    table = _read_parquet(path)
    if "task_index" not in table.column_names or table.num_rows == 0:
        raise DemoError(f"{path} lists no tasks (needs a task_index column and a row per task, "
                        f"has columns {table.column_names} and {table.num_rows} rows)")
    return table["task_index"].to_numpy()


def check_dataset(root: str | Path) -> tuple[DemoEmbodiments, list[int]]:
    """Check a demo dataset without loading it: schema, embodiments, every parquet file readable,
    each episode's frames recorded on the hand the metadata names and on a task meta/tasks.parquet
    lists.

    Args:
        root: the dataset's folder.

    Returns:
        (embodiments, lengths): its :class:`DemoEmbodiments`, and the length of each episode in frames,
        by ``episode_index``.

    Raises:
        DemoError: the first problem found, in one line naming the file.
    """
    root = Path(root)
    info = read_info(root)
    problems = schema_problems(info.get("features", {}))
    if problems:
        raise DemoError(f"{root / 'meta' / 'info.json'}: features do not match the lerobot_get demo schema: "
                        f"{'; '.join(problems)}")
    embodiments = read_embodiments(root)
    total = info.get("total_episodes")
    if total != len(embodiments.episodes):
        raise DemoError(f"{root / EMBODIMENTS_FILE} lists {len(embodiments.episodes)} episodes, "
                        f"{root / 'meta' / 'info.json'} says {total}")
    episode_files = sorted((root / "meta" / "episodes").glob("*/*.parquet"))
    lengths = np.zeros(total, dtype=np.int64)
    for path in episode_files:
        table = _read_parquet(path, ["episode_index", "length"])
        lengths[table["episode_index"].to_numpy()] = table["length"].to_numpy()
    tasks = _task_indices(root)
    codes = embodiments.codes()
    expected = np.array([hand_code(h) for h in embodiments.episodes] + [-1])  # -1: an episode not in the metadata
    for path in sorted((root / "data").glob("*/*.parquet")):
        table = _read_parquet(path, ["episode_index", "observation.hand_index", "task_index"])
        unknown_tasks = np.setdiff1d(table["task_index"].to_numpy(), tasks)
        if len(unknown_tasks):
            raise DemoError(f"{path}: frames have task_index {unknown_tasks.tolist()}, "
                            f"which {TASKS_FILE} does not list")
        episode = np.minimum(table["episode_index"].to_numpy(), total)
        code = table["observation.hand_index"].to_numpy().astype(np.int64)
        wrong = np.flatnonzero(code != expected[episode])
        if len(wrong):
            e = int(episode[wrong[0]])
            named = [codes.get(int(c), f"unknown code {int(c)}") for c in np.unique(code[episode == e])]
            raise DemoError(f"{path}: episode {e} has frames of hand(s) {named}, but {EMBODIMENTS_FILE} "
                            f"says {embodiments.episodes[e] if e < total else 'nothing (no such episode)'}")
    return embodiments, lengths.tolist()


def summarize(embodiments: DemoEmbodiments, lengths: list[int]) -> dict:
    """A checked dataset's hands and episodes as plain data (``demos info --json``).

    Args:
        embodiments: the dataset's hands.
        lengths: each episode's length in frames, by ``episode_index``.

    Returns:
        ``{"hands": [hand ids], "episodes": [{"episode_index", "hand", "length"}, ...]}``.
    """
    return {"hands": list(embodiments.hands),
            "episodes": [{"episode_index": i, "hand": h, "length": int(n)}
                         for i, (h, n) in enumerate(zip(embodiments.episodes, lengths, strict=True))]}


def demo_info(root: str | Path) -> dict:
    """What ``demos info`` shows: a dataset checked by :func:`check_dataset` and summed up.

    Args:
        root: the dataset's folder.

    Returns:
        :func:`summarize`'s dict with ``fps`` (frames per second) added.

    Raises:
        DemoError: the dataset fails a check.
    """
    return summarize(*check_dataset(root)) | {"fps": dataset_fps(root)}


def lengths_by_hand(info: dict) -> dict[str, list[int]]:
    """Episode lengths grouped by hand.

    Args:
        info: :func:`summarize`'s (or :func:`demo_info`'s) output.

    Returns:
        hand id -> the lengths (frames) of its episodes, in episode order.
    """
    by_hand: dict[str, list[int]] = {}
    for e in info["episodes"]:
        by_hand.setdefault(e["hand"], []).append(e["length"])
    return by_hand
