"""GET-Zero's Table 1 at CPU scale (``lerobot-get experiment table1``): each row x seed trained on one
demo dataset, scored on every hand of every category with the paper's metric; the run folders and their
resumption are :mod:`lerobot_get.eval.runs`'."""

from __future__ import annotations

import json
from dataclasses import asdict
from functools import partial
from pathlib import Path

from tqdm import tqdm

from lerobot_get.eval.report import EXPERTS_ROW, write_table
from lerobot_get.eval.runs import (
    ExperimentConfig,
    chosen_checkpoint,
    command_line,
    evaluate_hands,
    hands_scored_per_run,
    read_json,
    run_folder,
    scored,
    splits,
)
from lerobot_get.experts.policy import list_experts
from lerobot_get.jobs import Job, run_jobs
from lerobot_get.paths import SHIPPED_EXPERTS


def table1(config: ExperimentConfig, progress: bool = True, ray: str | None = None) -> dict:
    """Train and score every row x seed (resumable); write table1.json, table1.md and table1.png to ``out``.
    ``ray``: run the rows x seeds (and the experts' scoring) as Ray tasks (:func:`~lerobot_get.jobs.run_jobs`)."""
    out = Path(config.out)
    split = splits(config)
    on_workers = config if ray is None else config.resolved()
    shown = scored(config, split)
    hands = [h for hands in shown.values() for h in hands]
    expert_hands = [e["hand"] for e in list_experts(SHIPPED_EXPERTS) if e["hand"] in hands]
    pairs = list(dict.fromkeys((row, seed) for seed in range(config.seeds) for row in config.rows))
    validation = shown.get("validation", [])  # each run's checkpoint is chosen on these (none: its final one)
    per_run_hands = hands_scored_per_run(config, hands, validation)
    bar = tqdm(total=len(pairs) * per_run_hands + len(expert_hands), desc="table1 hands scored", unit="hand",
               disable=None if progress else True)
    experts_file = Path(on_workers.out) / "experts" / "eval.json"
    jobs = ([Job(EXPERTS_ROW, partial(evaluate_hands, "expert:", expert_hands, experts_file, config.protocol(),
                                      config.threads), config.threads, len(expert_hands))] if expert_hands else [])
    jobs += [Job(f"{row} seed {seed}", partial(_row_seed, on_workers, row, seed, split["train"], hands, validation),
                 config.threads, per_run_hands) for row, seed in pairs]
    results = run_jobs(jobs, ray, bar)
    bar.close()
    per_run: dict[str, dict[int, dict]] = {EXPERTS_ROW: {0: results.pop(0)}} if expert_hands else {}
    for (row, seed), scores in zip(pairs, results, strict=True):
        per_run.setdefault(row, {})[seed] = scores
    train_s = {row: {str(seed): read_json(run_folder(out, row, seed) / "run.json")["train_s"]
                     for seed in range(config.seeds)} for row in config.rows}
    selected = {row: {str(seed): json.loads((run_folder(out, row, seed) / "selection.json").read_text())
                      for seed in range(config.seeds)} for row in config.rows} if validation else None
    command = command_line("table1", config, ["--rows", *config.rows])
    return write_table(out, "table1", per_run, split, shown, config.protocol(), asdict(config), config.split_set,
                       command, train_s, selected)


def _row_seed(config: ExperimentConfig, row: str, seed: int, train: list[str], hands: list[str],
              validation: list[str], bar: tqdm | None = None) -> dict:
    """One row x seed: train (or resume, or find) its run on ``train``, choose its checkpoint on the
    ``validation`` hands (:func:`~lerobot_get.eval.runs.chosen_checkpoint`), then score it on ``hands``."""
    folder = run_folder(Path(config.out), row, seed)
    checkpoint = chosen_checkpoint(config, row, seed, folder, train, None, None, validation, bar)
    if bar is not None:
        bar.set_postfix_str(f"scoring {row} seed {seed}")
    return evaluate_hands(f"get:{checkpoint}", hands, folder / "eval.json", config.protocol(), config.threads, bar)
