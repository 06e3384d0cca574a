"""GET-Zero's Table 1 at CPU scale (``lerobot-get experiment table1``): each row x seed trained on one
demo dataset, scored on every hand of every category with the paper's metric; the run folders and their
resumption are :mod:`lerobot_get.eval.runs`'."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

from lerobot_get.eval.report import EXPERTS_ROW, write_table
from lerobot_get.eval.runs import (
    ExperimentConfig,
    command_line,
    evaluate_hands,
    read_json,
    run_folder,
    scored,
    splits,
    train_run,
)
from lerobot_get.experts.policy import list_experts
from lerobot_get.paths import SHIPPED_EXPERTS


def table1(config: ExperimentConfig, progress: bool = True) -> dict:
    """Train and score every row x seed (resumable); write table1.json, table1.md and table1.png to ``out``."""
    out = Path(config.out)
    split = splits(config)
    shown = scored(config, split)
    hands = [h for hands in shown.values() for h in hands]
    expert_hands = [e["hand"] for e in list_experts(SHIPPED_EXPERTS) if e["hand"] in hands]
    pairs = [(row, seed) for seed in range(config.seeds) for row in config.rows]
    bar = tqdm(total=len(pairs) * len(hands) + len(expert_hands), desc="table1 hands scored", unit="hand",
               disable=None if progress else True)
    per_run: dict[str, dict[int, dict]] = {}
    if expert_hands:
        per_run[EXPERTS_ROW] = {0: evaluate_hands("expert:", expert_hands, out / "experts" / "eval.json",
                                                  config.protocol(), config.threads, bar)}
    for row, seed in pairs:
        folder = run_folder(out, row, seed)
        bar.set_postfix_str(f"training {row} seed {seed} (log: {folder / 'train.log'})")
        checkpoint = train_run(config, row, seed, folder, split["train"], None)
        bar.set_postfix_str(f"scoring {row} seed {seed}")
        per_run.setdefault(row, {})[seed] = evaluate_hands(f"get:{checkpoint}", hands, folder / "eval.json",
                                                           config.protocol(), config.threads, bar)
    bar.close()
    train_s = {row: {str(seed): read_json(run_folder(out, row, seed) / "run.json")["train_s"]
                     for seed in range(config.seeds)} for row in config.rows}
    command = command_line("table1", config, ["--rows", *config.rows])
    return write_table(out, "table1", per_run, split, shown, config.protocol(), asdict(config), config.split_set,
                       command, train_s)
