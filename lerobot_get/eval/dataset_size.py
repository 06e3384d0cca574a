"""GET-Zero's Fig. 5 at CPU scale (``lerobot-get experiment dataset-size``): New Graph deg/s against the
number of train hands, on nested training sets."""

from __future__ import annotations

import json
from dataclasses import asdict
from functools import partial
from pathlib import Path

from tqdm import tqdm

from lerobot_get.datasets.embodiments import check_dataset
from lerobot_get.eval.paper import PAPER_SIZE_ORDER
from lerobot_get.eval.report import curves, plot_curves
from lerobot_get.eval.runs import (
    ExperimentConfig,
    ExperimentError,
    command_line,
    hands_scored_per_run,
    new_graph_point,
    run_folder,
    scored,
    splits,
)
from lerobot_get.files import write_atomic
from lerobot_get.jobs import Job, run_jobs


def size_order(train: list[str]) -> list[str]:
    """Train hands in the order Fig. 5's nested sets take them (first: 001, as GET-Zero's one-hand set)."""
    first = ["001"] if "001" in train else []
    known = [h for h in PAPER_SIZE_ORDER if h in train and h not in first]
    return first + known + sorted(h for h in train if h not in first and h not in known)


def dataset_size(config: ExperimentConfig, progress: bool = True, ray: str | None = None) -> dict:
    """Fig. 5: New Graph deg/s against the number of train hands (nested sets, ``size_order``), one
    budget for every run; the run on every train hand is Table 1's (same folder). Writes
    dataset_size.json (``points`` per run, ``curves`` row -> hands -> [mean, std] over seeds) and .png.
    ``ray``: run the runs as Ray tasks (:func:`~lerobot_get.jobs.run_jobs`)."""
    out = Path(config.out)
    split = splits(config)
    on_workers = config if ray is None else config.resolved()
    shown = scored(config, split)
    hands, validation = shown["new_graph"], shown.get("validation", [])  # each run's checkpoint is chosen on validation
    per_run = hands_scored_per_run(config, hands, validation)
    order = size_order(split["train"])
    too_many = [n for n in config.sizes if n > len(order)]
    if too_many or not config.sizes:
        raise ExperimentError(f"sizes {too_many or '(none)'}: the split set has {len(order)} train hands")
    episode_hands = check_dataset(config.dataset)[0].episodes  # hand id of each episode, read once
    points, jobs = [], {}  # a folder two points share (the same size twice) is one job
    for seed in range(config.seeds):
        for n in sorted(config.sizes):
            for row in config.rows:
                every = n == len(order)
                train = split["train"] if every else order[:n]
                folder = run_folder(Path(on_workers.out), row, seed, None if every else f"{n}hands")
                episodes = None if every else [i for i, h in enumerate(episode_hands) if h in train]
                points.append(({"hands": n, "train_hands": train}, folder))
                jobs.setdefault(folder, Job(f"{row} seed {seed} on {n} hand(s)", partial(
                    new_graph_point, on_workers, row, seed, folder, train, episodes, None, hands, validation),
                    config.threads, per_run))
    bar = tqdm(total=len(jobs) * per_run, desc="dataset-size hands scored", unit="hand",
               disable=None if progress else True)
    results = dict(zip(jobs, run_jobs(list(jobs.values()), ray, bar), strict=True))
    bar.close()
    points = [point | results[folder] for point, folder in points]
    result = {"curves": curves(points, "hands", sorted(config.sizes), config.rows, str), "points": points,
              "order": order, "new_graph_hands": hands,
              "command": command_line("dataset-size", config, ["--rows", *config.rows, "--sizes",
                                                               *map(str, config.sizes)]),
              "protocol": config.protocol(), "config": asdict(config)}
    write_atomic(out / "dataset_size.json", json.dumps(result, indent=1))
    plot_curves(result, out / "dataset_size.png", "train hands", "Fig. 5 at CPU scale: training-set size")
    return result
