"""How many demo hours to collect (``lerobot-get experiment data-hours``): New Graph deg/s against demo
hours per train hand, each hand's leading episodes."""

from __future__ import annotations

import json
from dataclasses import asdict
from functools import partial
from pathlib import Path

from tqdm import tqdm

from lerobot_get.datasets.embodiments import check_dataset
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


def leading_episodes(episode_hands: list[str], hands: list[str], hours: float) -> list[int]:
    """Each hand's first episodes (dataset order) that ``demos collect --hours HOURS`` would have
    recorded (full 20 s episodes; one that ended early at a drop still counts whole), as dataset indices.

    Args:
        episode_hands: hand id of each episode of the dataset.
        hours: demo time per hand (h); a hand with fewer episodes is refused."""
    from lerobot_get.datasets.collect import CollectConfig

    wanted = CollectConfig(hours=hours).episodes()
    chosen, taken = [], dict.fromkeys(hands, 0)
    for i, hand in enumerate(episode_hands):
        if hand in taken and taken[hand] < wanted:
            chosen.append(i)
            taken[hand] += 1
    short = {h: n for h, n in taken.items() if n < wanted}
    if short:
        raise ExperimentError(f"{hours} h per hand is {wanted} episodes, but the dataset holds only {short} "
                              f"of hands {sorted(short)}")
    return chosen


def data_hours(config: ExperimentConfig, progress: bool = True, ray: str | None = None) -> dict:
    """New Graph deg/s against demo hours per train hand (each hand's leading episodes, nested, counted
    as ``demos collect --hours`` counts them), one budget for every run: how many hours to collect. The
    run on the whole dataset is Table 1's (same folder). Writes data_hours.json (``points`` per run,
    ``curves`` row -> hours -> [mean, std]) and .png. ``ray``: run the runs as Ray tasks
    (:func:`~lerobot_get.jobs.run_jobs`)."""
    out = Path(config.out)
    split = splits(config)
    on_workers = config if ray is None else config.resolved()
    shown = scored(config, split)
    hands, validation = shown["new_graph"], shown.get("validation", [])  # each run's checkpoint is chosen on validation
    per_run = hands_scored_per_run(config, hands, validation)
    embodiments, lengths = check_dataset(config.dataset)
    points, jobs = [], {}  # a folder two points share (two hours that both take every episode) is one job
    for seed in range(config.seeds):
        for hours in sorted(config.hours):
            for row in config.rows:
                episodes = leading_episodes(embodiments.episodes, split["train"], hours)
                every = len(episodes) == len(lengths)
                folder = run_folder(Path(on_workers.out), row, seed, None if every else f"{hours:g}h")
                points.append(({"hours_per_hand": hours, "frames": sum(lengths[i] for i in episodes)}, folder))
                jobs.setdefault(folder, Job(f"{row} seed {seed} on {hours:g} h per hand", partial(
                    new_graph_point, on_workers, row, seed, folder, split["train"], None if every else episodes,
                    None if every else {"hours_per_hand": hours}, hands, validation), config.threads, per_run))
    bar = tqdm(total=len(jobs) * per_run, desc="data-hours hands scored", unit="hand",
               disable=None if progress else True)
    results = dict(zip(jobs, run_jobs(list(jobs.values()), ray, bar), strict=True))
    bar.close()
    points = [point | results[folder] for point, folder in points]
    result = {"curves": curves(points, "hours_per_hand", sorted(config.hours), config.rows, lambda h: f"{h:g}"),
              "points": points, "train_hands": split["train"], "new_graph_hands": hands,
              "samples_per_run": config.steps * config.batch_size,
              "command": command_line("data-hours", config,
                                      ["--rows", *config.rows, "--hours", *map(str, config.hours)]),
              "protocol": config.protocol(), "config": asdict(config)}
    write_atomic(out / "data_hours.json", json.dumps(result, indent=1))
    plot_curves(result, out / "data_hours.png", f"demo hours per train hand ({len(split['train'])} hands)",
                f"Data hours at {result['samples_per_run'] // 1000}k samples per run", log_x=True)
    return result
