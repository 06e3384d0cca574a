"""Combine demo datasets with LeRobot's ``aggregate_datasets``, keep their embodiments, publish them."""

from __future__ import annotations

from pathlib import Path

from lerobot_get.conventions import FPS
from lerobot_get.datasets.embodiments import (
    DemoEmbodiments,
    DemoError,
    check_dataset,
    dataset_fps,
    lengths_by_hand,
    summarize,
    write_embodiments,
)
from lerobot_get.datasets.schema import FEATURES
from lerobot_get.files import folder_sha256

PAPER = "https://arxiv.org/abs/2407.15002"
CITATION = """@article{patel2024getzero,
  title={GET-Zero: Graph Embodiment Transformer for Zero-shot Embodiment Generalization},
  author={Patel, Austin and Song, Shuran},
  journal={arXiv preprint arXiv:2407.15002},
  year={2024}
}"""


def merge_demos(roots: list[str | Path], out: str | Path, repo_id: str | None = None) -> dict:
    """One dataset at ``out`` holding every episode of ``roots`` in order, with their hands (LeRobot's
    ``aggregate_datasets``, then ``meta/embodiments.json`` and the dataset card).

    Args:
        roots: the demo datasets' folders, each checked first (:func:`check_dataset`).
        out: the merged dataset's folder; must not exist, nor lie inside an input.
        repo_id: its repo id (default ``local/<out name>``).

    Returns:
        :func:`summarize` of the merged dataset, checked again after writing.

    Raises:
        DemoError: no input; an input given twice or a copy of another (same ``folder_sha256``); ``out``
            exists or is inside an input; frame rates differ; a hand described differently in two
            inputs, or two hands sharing a code; an input fails its check.
    """
    from lerobot.datasets.aggregate import aggregate_datasets

    roots, out = [Path(r) for r in roots], Path(out)
    if not roots:
        raise DemoError("nothing to merge: give at least one dataset")
    if out.exists():
        raise DemoError(f"{out} exists; the merged dataset needs a new folder")
    for k, root in enumerate(roots):
        for earlier in roots[:k]:
            if root.exists() and earlier.exists() and root.samefile(earlier):
                raise DemoError(f"{root} is given twice ({earlier} and {root}): merging a dataset with itself "
                                "would duplicate every episode")
        if out.resolve().is_relative_to(root.resolve()):
            raise DemoError(f"--out {out} is inside the input dataset {root}: the merge would write into what it reads")
    embodiments, fps, contents = None, {}, {}
    for root in roots:
        part, _ = check_dataset(root)
        content = folder_sha256(root)  # a copy is the same dataset: its episodes would be there twice
        if content in contents:
            raise DemoError(f"{root} holds the same episodes as {contents[content]} (identical meta/ and data files): "
                            "merging a dataset with a copy of itself would duplicate every episode")
        contents[content] = root
        fps[root] = dataset_fps(root)
        if len(set(fps.values())) > 1:
            raise DemoError(f"{root} is recorded at {fps[root]} fps, {roots[0]} at {fps[roots[0]]}: "
                            "datasets of different frame rates cannot be merged")
        try:
            embodiments = part if embodiments is None else embodiments + part
        except DemoError as e:
            raise DemoError(f"{root}: {e}") from None
    aggregate_datasets([f"local/{i}" for i in range(len(roots))], repo_id or f"local/{out.name}",
                       roots=roots, aggr_root=out)
    write_embodiments(out, embodiments)
    embodiments, lengths = check_dataset(out)
    write_card(out, embodiments, lengths, repo_id)
    return summarize(embodiments, lengths)


def card_description(embodiments: DemoEmbodiments, lengths: list[int]) -> str:
    """What the dataset card says about the hands, task, rate and features.

    Args:
        embodiments: the dataset's hands.
        lengths: each episode's length in frames.

    Returns:
        Markdown: the task, a table of hands (joints, episodes, hours at 20 Hz), the features and the
        action convention.
    """
    counts = lengths_by_hand(summarize(embodiments, lengths))
    rows = "\n".join(f"| {h} | {embodiments.hands[h].dof} | {len(n)} | {sum(n) / FPS / 3600:.2f} |"
                     for h, n in counts.items())
    features = "\n".join(f"| `{k}` | {f['shape'][0]} | {', '.join(f['names'][:3])}"
                         f"{', ...' if len(f['names']) > 3 else ''} |" for k, f in FEATURES.items())
    return f"""Expert demonstrations of in-hand cube rotation on LEAP hand variants, made with
`lerobot_get` (GET-Zero, Patel & Song) in a MuJoCo simulator: each hand's PPO
expert rotates a 7.5 cm cube counter-clockwise about the vertical axis, {FPS} Hz, domain
randomisation on (cube size, mass, friction, centre of mass), no pushes.

Task: "Rotate the cube counter-clockwise about the vertical axis with the fingers."

| hand | joints | episodes | hours |
|---|---|---|---|
{rows}

Every frame has 16 slots, one per LEAP motor id, whatever the hand; `observation.joint_mask` marks the
motors the hand has and `observation.hand_index` names the hand. The hands' full descriptions (spec and
URDF) are in `meta/embodiments.json`, with the hand of every episode:
`lerobot_get.datasets.read_embodiments(root)` reads them.

| feature | size | names |
|---|---|---|
{features}

Actions are delta targets: target = clip(target + action / 24, joint limits)."""


def write_card(root: str | Path, embodiments: DemoEmbodiments, lengths: list[int], repo_id: str | None = None) -> Path:
    """The dataset card LeRobot's ``push_to_hub`` publishes, also written to ``root/README.md``.

    Args:
        root: the dataset's folder.
        embodiments: its hands.
        lengths: each episode's length in frames.
        repo_id: the repo id the card names (default ``local/<folder name>``).

    Returns:
        The path written, ``root/README.md``.
    """
    from lerobot.datasets.dataset_metadata import LeRobotDatasetMetadata
    from lerobot.datasets.utils import create_lerobot_dataset_card

    root = Path(root)
    meta = LeRobotDatasetMetadata(repo_id or f"local/{root.name}", root=root)
    card = create_lerobot_dataset_card(tags=CARD_TAGS, dataset_info=meta.info, **card_kwargs(embodiments, lengths),
                                       repo_id=repo_id)
    path = root / "README.md"
    card.save(path)
    return path


CARD_TAGS = ["lerobot_get", "get-zero", "leap_hand", "dexterous-manipulation", "simulation"]


def card_kwargs(embodiments: DemoEmbodiments, lengths: list[int]) -> dict:
    """The card fields LeRobot's ``create_lerobot_dataset_card`` and ``push_to_hub`` take.

    Args:
        embodiments: the dataset's hands.
        lengths: each episode's length in frames.

    Returns:
        ``dataset_description`` (:func:`card_description`), ``paper``, ``citation_bibtex``, ``license``.
    """
    return {"dataset_description": card_description(embodiments, lengths), "paper": PAPER, "citation_bibtex": CITATION,
            "license": "apache-2.0"}


def push_demos(root: str | Path, repo_id: str, private: bool = False) -> None:
    """Upload a checked demo dataset (``meta/embodiments.json`` included) with its card.

    Args:
        root: the dataset's folder.
        repo_id: the Hub dataset repo, ``owner/name``.
        private: create the repo private.

    Raises:
        DemoError: the dataset fails :func:`check_dataset` (nothing is uploaded).
    """
    from lerobot.datasets import LeRobotDataset

    embodiments, lengths = check_dataset(root)
    dataset = LeRobotDataset(repo_id, root=root)
    dataset.push_to_hub(tags=CARD_TAGS, private=private, push_videos=False, **card_kwargs(embodiments, lengths))
