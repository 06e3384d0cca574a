"""GET-Zero's Table 1 and Fig. 5 at CPU scale: each row x seed trained on one demo dataset, scored on
every hand of every category with the paper's metric.

Training is ``lerobot-train --policy.type=get`` itself, run as a subprocess (the user's policy,
processors, optimiser and scheduler), with one budget for every row. Everything is resumable: a
finished run is skipped, an interrupted one resumes from its last checkpoint (``--resume``), and each
hand's score is kept as soon as it is measured. Layout of ``out``::

    <row>/seed<s>/train/          lerobot-train's output_dir (checkpoints/<step>/pretrained_model)
    <row>/seed<s>/run.json        the training settings, hands, wall time
    <row>/seed<s>/eval.json       per-hand scores
    <row>/seed<s>_<n>hands/       the same, trained on the first n train hands only (Fig. 5)
    <row>/seed<s>_<h>h/           the same, trained on the first h hours of each train hand's demos
    experts/eval.json             the shipped experts, same protocol
    table1.{json,md,png}, dataset_size.{json,png}, data_hours.{json,png}
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lerobot_get.datasets.embodiments import check_dataset
from lerobot_get.errors import ActionError, LerobotGetError
from lerobot_get.experts.policy import list_experts
from lerobot_get.files import file_sha256, write_atomic
from lerobot_get.hands import SPLITS, get_hand, split_set, split_set_names
from lerobot_get.paths import SHIPPED_EXPERTS
from lerobot_get.policies.get.configuration_get import ABLATIONS, PRESETS

DEFAULT_ROWS = ("GET", "ET", "ET+DFS")
EXPERTS_ROW = "RL experts"
CATEGORY_NAMES = {"train": "Training", "validation": "Validation", "new_graph": "New Graph", "new_geo": "New Geo",
                  "new_graph_geo": "New Graph & Geo"}
# GET-Zero Table 1 (deg/s, mean over 5 seeds), for the reader's comparison only.
PAPER = {"RL experts": {"train": 16.50},
         **{row: dict(zip(SPLITS, scores)) for row, scores in {
             "ET": (14.82, 8.68, 12.92, 8.12), "ET+DFS": (15.03, 6.45, 14.37, 6.27),
             "ET+SL": (14.68, 8.19, 12.71, 7.60), "ET+PE+SE": (16.03, 9.65, 15.30, 9.05),
             "ET+PE+SL": (16.10, 9.56, 15.59, 8.81), "ET+SE+SL": (16.24, 10.04, 15.74, 9.75),
             "GET": (16.32, 10.07, 15.80, 9.75)}.items()}}
# Fig. 5's nested training sets: GET-Zero's shuffled order (DatasetSize*.yaml) where it names our train
# hands, the rest by id; one hand is 001, as in GET-Zero's DatasetSize1.
PAPER_SIZE_ORDER = ("127", "009", "121", "023", "131", "154", "002", "169", "103", "123")


class ExperimentError(LerobotGetError):
    """An experiment that cannot start or go on (bad settings, a failed training run)."""


def check_policy_args(policy_args: tuple[str, ...]) -> None:
    """Extra lerobot-train flags must be ``--policy.NAME=VALUE`` (ValueError otherwise)."""
    bad = [a for a in policy_args if not a.startswith("--policy.") or "=" not in a]
    if bad:
        raise ValueError(f"policy_args must be lerobot-train flags --policy.NAME=VALUE, got {bad}")


@dataclass
class ExperimentConfig:
    """One training budget and one evaluation protocol for every row of Table 1 and Fig. 5."""

    dataset: str                                   # a demo dataset (lerobot-get demos collect) of the train hands
    out: str = "outputs/table1"
    rows: tuple[str, ...] = DEFAULT_ROWS           # keys of configuration_get.ABLATIONS (Fig. 5: GET, ET)
    seeds: int = 3
    split_set: str = "cpu_scale"
    preset: str = "small"
    steps: int = 4000                              # lerobot-train steps per run
    batch_size: int = 64
    lr: float = 5e-4
    save_freq: int = 1000                          # checkpoints an interrupted run resumes from
    envs: int = 32                                 # evaluation: envs x control steps per hand, seed 0
    eval_steps: int = 400
    threads: int = 2
    hands_per_category: int | None = None          # score only the first k hands of each category
    sizes: tuple[int, ...] = (1, 3, 5, 10)         # Fig. 5: numbers of train hands (nested sets)
    hours: tuple[float, ...] = (0.05, 0.1, 0.2)    # data-hours: demo hours per train hand (nested sets)
    policy_args: tuple[str, ...] = ()              # more lerobot-train flags for every row, e.g. a regulariser

    def __post_init__(self):
        self.rows = tuple(self.rows)
        self.sizes = tuple(self.sizes)
        self.hours = tuple(self.hours)
        self.policy_args = tuple(self.policy_args)
        check_policy_args(self.policy_args)
        unknown = [r for r in self.rows if r not in ABLATIONS]
        if unknown or not self.rows:
            raise ValueError(f"rows {unknown or '(none)'} unknown: choose from {', '.join(ABLATIONS)}")
        if self.split_set not in split_set_names():
            raise ValueError(f"split set {self.split_set!r} unknown: choose from {', '.join(split_set_names())}")
        if self.preset not in PRESETS:
            raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {self.preset!r}")
        if min(self.seeds, self.steps, self.batch_size, self.save_freq, self.envs, self.threads) < 1 or self.lr <= 0:
            raise ValueError(f"seeds, steps, batch_size, save_freq, envs and threads must be >= 1 and lr > 0, got "
                             f"{self.seeds}, {self.steps}, {self.batch_size}, {self.save_freq}, {self.envs}, "
                             f"{self.threads}, lr {self.lr}")
        if self.eval_steps <= 3:
            raise ValueError(f"eval_steps must be > 3, got {self.eval_steps}")
        if self.hands_per_category is not None and self.hands_per_category < 1:
            raise ValueError(f"hands_per_category must be >= 1, got {self.hands_per_category}")
        if any(n < 1 for n in self.sizes):
            raise ValueError(f"sizes must be >= 1 train hands, got {list(self.sizes)}")
        if any(h <= 0 for h in self.hours):
            raise ValueError(f"hours must be > 0 per train hand, got {list(self.hours)}")

    def training(self) -> dict:
        """What a run's checkpoint depends on (a folder trained otherwise is refused, not mixed in): the
        dataset by its path and its content, so a dataset replaced under the same path is not reused."""
        from lerobot_get.files import folder_sha256

        return {"dataset": str(Path(self.dataset).resolve()), "dataset_sha256": folder_sha256(Path(self.dataset)),
                "preset": self.preset, "steps": self.steps,
                "batch_size": self.batch_size, "lr": self.lr} | ({"policy_args": list(self.policy_args)}
                                                                 if self.policy_args else {})

    def protocol(self) -> dict:
        return {"envs": self.envs, "steps": self.eval_steps, "seed": 0, "physics": "fast"}


def splits(config: ExperimentConfig) -> dict[str, list[str]]:
    """The split set's hands for this dataset. Train: the split's train hands that have a shipped expert
    meeting the bar and episodes in the dataset (a dataset hand outside the train split is refused: it
    would leak into the zero-shot categories)."""
    embodiments, _ = check_dataset(config.dataset)
    in_dataset = list(embodiments.hands)
    experts = [e["hand"] for e in list_experts(SHIPPED_EXPERTS) if e["passes"]]
    train_split = split_set(config.split_set, experts)["train"]
    outside = [h for h in in_dataset if h not in train_split]
    if outside:
        raise ExperimentError(f"dataset {config.dataset} has episodes of hands {outside}, which are not train hands "
                              f"of split set {config.split_set} ({' '.join(train_split)})")
    split = split_set(config.split_set, [h for h in experts if h in in_dataset])
    split["train"] = [h for h in split["train"] if h in in_dataset]
    split["validation"] = split_set(config.split_set, experts)["validation"]  # never in a dataset: held out
    return split


def scored(config: ExperimentConfig, split: dict[str, list[str]]) -> dict[str, list[str]]:
    """The hands each category is scored on (the first ``hands_per_category``; training uses all), in the
    order of :func:`categories`; a split set without validation hands has no validation category."""
    return {c: split[c][: config.hands_per_category] for c in categories(split)}


def categories(split: dict[str, list[str]]) -> list[str]:
    """The categories a table shows: training, validation (where the split set has it), the three tests."""
    return [c for c in ("train", "validation", *SPLITS[1:]) if split.get(c)]


def size_order(train: list[str]) -> list[str]:
    """Train hands in the order Fig. 5's nested sets take them (first: 001, as GET-Zero's one-hand set)."""
    first = ["001"] if "001" in train else []
    known = [h for h in PAPER_SIZE_ORDER if h in train and h not in first]
    return first + known + sorted(h for h in train if h not in first and h not in known)


def run_folder(out: Path, row: str, seed: int, subset: str | None = None) -> Path:
    """A run's folder; ``subset`` names a part of the dataset (``3hands``, ``0.05h``), None for all of it."""
    return out / row.replace("+", "_") / (f"seed{seed}" if subset is None else f"seed{seed}_{subset}")


def train_args(config: ExperimentConfig, row: str, seed: int, output_dir: Path,
               episodes: list[int] | None, init: Path | None = None) -> list[str]:
    """``lerobot-train`` arguments for one row and seed: a fresh GET policy with the row's ablation flags
    and ``config.policy_args``, or with ``init`` a fine-tune of that ``pretrained_model`` (its own flags)."""
    root = Path(config.dataset)
    policy = ([f"--policy.path={init}"] if init is not None else
              ["--policy.type=get", f"--policy.preset={config.preset}",
               *(f"--policy.{k}={str(v).lower()}" for k, v in ABLATIONS[row].items()), *config.policy_args])
    args = [*policy, f"--policy.optimizer_lr={config.lr}",
            f"--dataset.repo_id=local/{root.name}", f"--dataset.root={root}", "--policy.device=cpu",
            "--policy.push_to_hub=false", "--wandb.enable=false", f"--steps={config.steps}",
            f"--batch_size={config.batch_size}", f"--seed={seed}", f"--save_freq={config.save_freq}",
            "--num_workers=0", "--log_freq=500", f"--output_dir={output_dir}"]
    if episodes is not None:
        args.append(f"--dataset.episodes=[{','.join(map(str, episodes))}]")
    return args


def _read_json(path: Path) -> dict | None:
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ExperimentError(f"{path} is not valid JSON ({e}); move it away to redo that piece") from None


def train_run(config: ExperimentConfig, row: str, seed: int, folder: Path, hands: list[str],
              episodes: list[int] | None, subset: dict | None = None, init: Path | None = None) -> Path:
    """Train (or resume, or find) one run; returns its final ``pretrained_model`` folder. ``subset``:
    what selected ``episodes``, kept in the run's settings (e.g. ``{"hours_per_hand": 0.05}``); ``init``:
    a ``pretrained_model`` to fine-tune instead of a fresh policy (DAgger rounds)."""
    from lerobot.common.train_utils import get_step_identifier

    settings = (config.training() | {"row": row, "seed": seed, "hands": hands} | (subset or {})
                | ({"init": str(init)} if init is not None else {}))
    run = _read_json(folder / "run.json")
    if run is not None and run["settings"] != settings:
        before = run["settings"]
        changed = sorted(k for k in settings.keys() | before.keys() if before.get(k) != settings.get(k))
        raise ExperimentError(f"{folder} was trained with other settings ({', '.join(changed)} differ: e.g. the "
                              f"dataset was replaced); use another --out")
    train = folder / "train"
    final = train / "checkpoints" / get_step_identifier(config.steps, config.steps) / "pretrained_model"
    if run is not None and run.get("finished") and (final / "model.safetensors").exists():
        return final
    folder.mkdir(parents=True, exist_ok=True)
    resume = train / "checkpoints" / "last" / "pretrained_model" / "train_config.json"
    if run is not None and resume.exists():
        args = [f"--config_path={resume}", "--resume=true"]
    else:
        shutil.rmtree(train, ignore_errors=True)  # a run that never checkpointed: start again
        args = train_args(config, row, seed, train, episodes, init)
        run = {"settings": settings, "train_s": 0.0, "finished": False}
    write_atomic(folder / "run.json", json.dumps(run, indent=1))
    start = time.perf_counter()
    env = os.environ | {"HF_HUB_OFFLINE": "1"}
    with open(folder / "train.log", "a") as log:
        code = subprocess.run([sys.executable, "-m", "lerobot.scripts.lerobot_train", *args], stdout=log,
                              stderr=subprocess.STDOUT, env=env).returncode
    run["train_s"] = round(run["train_s"] + time.perf_counter() - start, 1)
    run["finished"] = code == 0 and (final / "model.safetensors").exists()
    write_atomic(folder / "run.json", json.dumps(run, indent=1))
    if not run["finished"]:
        raise ExperimentError(f"lerobot-train for {row} seed {seed} stopped (exit {code}) before step {config.steps}; "
                              f"see {folder / 'train.log'} (run again to resume)")
    return final


def _weights_file(hand_spec: str) -> Path:
    """The weights ``hand_spec`` (``get:CHECKPOINT``, ``expert:ID``) scores with: a checkpoint's
    ``model.safetensors``, or the shipped expert's ``policy.pt``."""
    from lerobot_get.experts.policy import resolve_expert

    if hand_spec.startswith("get:"):
        return Path(hand_spec.removeprefix("get:")) / "model.safetensors"
    return resolve_expert(hand_spec)


HANDS_PER_BATCH = 12  # hands scored together: one policy call per step for all their envs; kept after each batch


def evaluate_hands(spec: str, hands: list[str], path: Path, protocol: dict, threads: int = 2,
                   bar: tqdm | None = None) -> dict:
    """Score ``spec`` (``get:CHECKPOINT``, or ``expert:`` for each hand's own expert) on each hand with
    ``protocol`` (``ExperimentConfig.protocol()``), ``HANDS_PER_BATCH`` hands at a time in one simulation
    (:func:`~lerobot_get.sim.evaluate.evaluate_many`), keeping each batch's results in ``path`` as it finishes.

    A kept result is reused only while the weights and the hand's grasp pose are the ones it was scored
    with (``weights_sha256``, ``grasp_pose``): another checkpoint under the same name, a re-shipped expert,
    or a hand whose episodes now start around another pose, is scored again. Results kept before these
    were recorded count as scored with the whole thumb's pose, which every hand had until the 3-joint
    thumb got its own."""
    from lerobot_get.eval.sim_policy import hands_policy_factory
    from lerobot_get.sim.evaluate import evaluate_many

    saved = _read_json(path) or {"protocol": protocol, "hands": {}}
    if saved["protocol"] != protocol:
        raise ExperimentError(f"{path} holds scores of another protocol ({saved['protocol']}); use another --out")
    path.parent.mkdir(parents=True, exist_ok=True)
    digests: dict[Path, str] = {}  # a checkpoint scored on every hand is hashed once
    todo, stamps = [], {}
    for hand_id in hands:
        weights = _weights_file(spec + hand_id if spec == "expert:" else spec)
        if weights not in digests:
            digests[weights] = file_sha256(weights)
        hand = get_hand(hand_id)
        stamps[hand_id] = {"weights_sha256": digests[weights], "grasp_pose": [round(float(a), 4)
                                                                               for a in hand.grasp_pose]}
        kept = saved["hands"].get(hand_id) or {}
        # kept before the pose was recorded: scored with the whole thumb's pose, a 3-joint thumb's no longer
        kept_pose = kept.get("grasp_pose", None if hand.has_short_thumb else stamps[hand_id]["grasp_pose"])
        if (not kept or kept.get("weights_sha256", digests[weights]) != digests[weights]
                or kept_pose != stamps[hand_id]["grasp_pose"]):
            todo.append(hand)
        elif bar is not None:
            bar.update(1)
    factory = hands_policy_factory(spec)
    for first in range(0, len(todo), HANDS_PER_BATCH):
        batch = todo[first:first + HANDS_PER_BATCH]
        start = time.perf_counter()
        try:
            results = evaluate_many(batch, factory, envs=protocol["envs"], steps=protocol["steps"],
                                    seed=protocol["seed"], physics=protocol["physics"], threads=threads, progress=False)
        except ActionError as e:
            raise ActionError(f"{spec} on hands {' '.join(h.id for h in batch)}: {e}") from None
        seconds = round((time.perf_counter() - start) / len(batch), 1)  # the batch's wall time, per hand
        for hand, result in zip(batch, results, strict=True):
            saved["hands"][hand.id] = result | {"eval_s": seconds, "batch": len(batch)} | stamps[hand.id]
        write_atomic(path, json.dumps(saved, indent=1))
        if bar is not None:
            bar.update(len(batch))
    return {h: saved["hands"][h] for h in hands}


def _category_scores(per_hand: dict, hands: list[str]) -> tuple[float, float] | None:
    scored = [per_hand[h] for h in hands if h in per_hand]
    if not scored:
        return None
    return float(np.mean([r["deg_per_s"] for r in scored])), float(np.mean([r["drops_per_min"] for r in scored]))


def _mean_std(values: list[float]) -> list[float]:
    return [round(float(np.mean(values)), 3), round(float(np.std(values)), 3)]


def _row_summary(runs: dict[int, dict], split: dict[str, list[str]]) -> dict:
    """The shape other tools read: per category ``[mean, std]`` over seeds of the category mean (deg/s),
    ``seeds``, ``per_hand`` ``[mean, std]`` over seeds; drops/min the same way beside them."""
    out, drops = {}, {}
    for category, hands in split.items():
        scores = [s for s in (_category_scores(r, hands) for r in runs.values()) if s is not None]
        if scores:
            out[category] = _mean_std([s[0] for s in scores])
            drops[category] = _mean_std([s[1] for s in scores])
    scored_hands = [h for hands in split.values() for h in hands if any(h in r for r in runs.values())]
    return out | {"seeds": len(runs), "drops_per_min": drops,
                  "per_hand": {h: _mean_std([r[h]["deg_per_s"] for r in runs.values() if h in r])
                               for h in scored_hands},
                  "per_hand_drops_per_min": {h: _mean_std([r[h]["drops_per_min"] for r in runs.values() if h in r])
                                             for h in scored_hands}}


def _command(verb: str, config: ExperimentConfig, extra: list[str]) -> str:
    """The CLI line that makes (or resumes) this result: every setting spelt out."""
    return " ".join(["lerobot-get", "experiment", verb, "--dataset", config.dataset, "--out", config.out, "--seeds",
                     str(config.seeds), "--split-set", config.split_set, "--preset", config.preset, "--steps",
                     str(config.steps), "--batch-size", str(config.batch_size), "--lr", str(config.lr), "--envs",
                     str(config.envs), "--eval-steps", str(config.eval_steps), *extra]
                    + (["--hands-per-category", str(config.hands_per_category)] if config.hands_per_category else []))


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
    train_s = {row: {str(seed): _read_json(run_folder(out, row, seed) / "run.json")["train_s"]
                     for seed in range(config.seeds)} for row in config.rows}
    command = _command("table1", config, ["--rows", *config.rows])
    return _write_table(out, "table1", per_run, split, shown, config.protocol(), asdict(config), config.split_set,
                        command, train_s)


def _write_table(out: Path, name: str, per_run: dict, split: dict, shown: dict, protocol: dict, config: dict,
                 split_set_name: str, command: str, train_s: dict | None = None) -> dict:
    """``rows`` (see ``_row_summary``), ``splits``, ``command``; the raw per-seed scores under ``runs``."""
    table = {"rows": {row: _row_summary(runs, shown) for row, runs in per_run.items()}, "splits": split,
             "validation": split.get("validation", []),
             "selection": "each run's final checkpoint (no round, epoch or setting chosen by score)",
             "command": command, "scored": shown, "split_set": split_set_name, "protocol": protocol,
             "config": config, "train_s": train_s,
             "runs": {row: {str(seed): r for seed, r in runs.items()} for row, runs in per_run.items()}}
    write_atomic(out / f"{name}.json", json.dumps(table, indent=1))
    write_atomic(out / f"{name}.md", table_markdown(table))
    plot_table1(table, out / f"{name}.png")
    return table


def trained_hands(checkpoint: Path) -> list[str] | None:
    """The hands a ``lerobot-train`` checkpoint learned from: the episodes of its ``train_config.json``
    dataset (``--dataset.episodes`` when given), read from that dataset's embodiments; None when the
    dataset is not on this machine. A fine-tune counts its own dataset only (a DAgger aggregate holds
    the earlier data too)."""
    from lerobot_get.datasets.embodiments import EMBODIMENTS_FILE, read_embodiments

    train_config = _read_json(checkpoint / "train_config.json")
    dataset = (train_config or {}).get("dataset") or {}
    if not dataset.get("root") or not (Path(dataset["root"]) / EMBODIMENTS_FILE).exists():
        return None
    episodes = read_embodiments(dataset["root"]).episodes
    return sorted({episodes[i] for i in (dataset.get("episodes") or range(len(episodes)))})


def zero_shot(policies: dict[str, str], out: str | Path, split_set_name: str = "cpu_scale",
              hands_per_category: int | None = 2, envs: int = 32, eval_steps: int = 400, threads: int = 2,
              progress: bool = True) -> dict:
    """Trained checkpoints (name -> ``pretrained_model`` folder) and the shipped experts, scored like
    Table 1 on the first ``hands_per_category`` hands of each category; zero_shot.{json,md,png} in ``out``.
    Training (and so New Geo, their extensions) is the split set's train hands with a shipped expert
    that every policy learned from (:func:`trained_hands`; all of them where no dataset is on this machine).

    Args:
        policies: row name (e.g. GET, ET) -> checkpoint folder; the names GET, ET and ET+DFS get the ratio line.
        hands_per_category: None for every hand.
        envs, eval_steps: the protocol per hand (control steps at 20 Hz)."""
    config = ExperimentConfig(dataset="", out=str(out), split_set=split_set_name, envs=envs, eval_steps=eval_steps,
                              threads=threads, hands_per_category=hands_per_category)
    out = Path(out)
    for name, path in policies.items():
        if not (Path(path) / "config.json").exists():
            raise ExperimentError(f"policy {name}: {path} is not a LeRobot checkpoint folder (no config.json)")
    experts = list_experts(SHIPPED_EXPERTS)
    passing = [e["hand"] for e in experts if e["passes"]]
    seen = {name: trained_hands(Path(path)) for name, path in policies.items()}
    known = [set(hands) for hands in seen.values() if hands is not None]
    # Training = the hands every policy learned from (as far as their datasets are on this machine)
    split = split_set(split_set_name, [h for h in passing if all(h in k for k in known)])
    split["validation"] = split_set(split_set_name, passing)["validation"]  # held out of every training set
    shown = scored(config, split)
    hands = [h for hands in shown.values() for h in hands]
    expert_hands = [e["hand"] for e in experts if e["hand"] in hands]
    bar = tqdm(total=len(policies) * len(hands) + len(expert_hands), desc="zero-shot hands scored", unit="hand",
               disable=None if progress else True)
    per_run = {EXPERTS_ROW: {0: evaluate_hands("expert:", expert_hands, out / "experts" / "eval.json",
                                               config.protocol(), threads, bar)}}
    for name, path in policies.items():
        bar.set_postfix_str(name)
        per_run[name] = {0: evaluate_hands(f"get:{path}", hands, out / name.replace("+", "_") / "eval.json",
                                           config.protocol(), threads, bar)}
    bar.close()
    settings = {"policies": {k: str(v) for k, v in policies.items()}, "hands_per_category": hands_per_category,
                "trained_on": seen}
    command = " ".join(["lerobot-get", "experiment", "zero-shot", *(f"--policy {k}={v}" for k, v in policies.items()),
                        "--out", str(out), "--split-set", split_set_name, "--envs", str(envs), "--eval-steps",
                        str(eval_steps)] + (["--hands-per-category", str(hands_per_category)]
                                            if hands_per_category else []))
    return _write_table(out, "zero_shot", per_run, split, shown, config.protocol(), settings, split_set_name, command)


def _cell(summary: dict, category: str) -> str:
    if category not in summary:
        return "–"
    (mean, std), drops = summary[category], summary["drops_per_min"][category][0]
    return f"{mean:.2f}{f' ± {std:.2f}' if summary['seeds'] > 1 else ''} ({drops:.1f})"


def table_markdown(table: dict) -> str:
    """The paper's layout: deg/s mean ± std over seeds (drops/min), then the paper's figures."""
    rows, shown = table["rows"], list(table["scored"])
    lines = ["| | " + " | ".join(CATEGORY_NAMES[c] for c in shown) + " |", "|---" * (len(shown) + 1) + "|"]
    for row, summary in rows.items():
        lines.append(f"| {row} | " + " | ".join(_cell(summary, c) for c in shown) + " |")
    baselines = [r for r in ("ET", "ET+DFS") if r in rows]
    if "GET" in rows and baselines:
        ratios = []
        for c in shown:
            best = max((rows[b][c][0] for b in baselines if c in rows[b]), default=None)
            get = rows["GET"][c][0] if c in rows["GET"] else None
            ratios.append(f"{get / best:.2f}x" if best and best > 0 and get is not None else "–")
        lines.append("| GET / best of " + ", ".join(baselines) + " | " + " | ".join(ratios) + " |")
    seeds = max((s["seeds"] for s in rows.values()), default=0)
    protocol = table["protocol"]
    lines += ["", f"deg/s (drops/min), mean ± std over {seeds} seed(s); each category the mean over its hands; "
              f"{protocol['envs']} envs x {protocol['steps']} control steps per hand, seed {protocol['seed']}. "
              f"RL experts: the shipped experts, same protocol, hands with an expert only.",
              "Hands: " + "; ".join(f"{CATEGORY_NAMES[c]} {' '.join(table['scored'][c])}" for c in shown), "",
              "GET-Zero (paper, 5 seeds): | " + " | ".join(CATEGORY_NAMES[c] for c in SPLITS) + " |"]
    for row in rows:
        if row in PAPER:
            lines.append(f"- {row}: " + " | ".join(f"{PAPER[row][c]:.2f}" if c in PAPER[row] else "–" for c in SPLITS))
    return "\n".join(lines) + "\n"


def plot_table1(table: dict, path: Path) -> Path:
    """Grouped bars: deg/s per category for each row, error bars = std over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = table["rows"]
    fig, ax = plt.subplots(figsize=(8, 4))
    width = 0.8 / max(len(rows), 1)
    shown = list(table["scored"])
    x = np.arange(len(shown))
    for i, (row, summary) in enumerate(rows.items()):
        values = [summary[c][0] if c in summary else np.nan for c in shown]
        errors = [summary[c][1] if c in summary else 0.0 for c in shown]
        ax.bar(x + (i - (len(rows) - 1) / 2) * width, values, width, yerr=errors, capsize=3, label=row)
    ax.set_xticks(x, [CATEGORY_NAMES[c] for c in shown])
    ax.set_ylabel("cube rotation (deg/s)")
    seeds = max((s["seeds"] for s in rows.values()), default=0)
    ax.set_title(f"deg/s by category ({table['split_set']} split set, {seeds} seed(s))")
    ax.axhline(0, color="black", linewidth=0.6)
    ax.legend(fontsize=8, ncols=min(len(rows), 4))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _new_graph_point(config: ExperimentConfig, row: str, seed: int, folder: Path, train: list[str],
                     episodes: list[int] | None, subset: dict | None, hands: list[str], bar: tqdm) -> dict:
    """Train (or find) one run on part of the dataset and score it on the New Graph ``hands``."""
    checkpoint = train_run(config, row, seed, folder, train, episodes, subset)
    scores = evaluate_hands(f"get:{checkpoint}", hands, folder / "eval.json", config.protocol(), config.threads, bar)
    deg, drops = _category_scores(scores, hands)
    return {"row": row, "seed": seed, "new_graph": round(deg, 3), "new_graph_drops_per_min": round(drops, 3)}


def _curves(points: list[dict], key: str, values: list, rows: tuple[str, ...], name) -> dict:
    """row -> ``name(value)`` -> [mean, std] over seeds of the points' New Graph deg/s at each ``key`` value."""
    return {row: {name(v): _mean_std([p["new_graph"] for p in points if p["row"] == row and p[key] == v])
                  for v in values} for row in rows}


def plot_curves(result: dict, path: Path, xlabel: str, title: str, log_x: bool = False) -> Path:
    """New Graph deg/s against the curves' x (train hands, demo hours), one line per row, error bars = std
    over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for row, curve in result["curves"].items():
        ax.errorbar([float(x) for x in curve], [v[0] for v in curve.values()], yerr=[v[1] for v in curve.values()],
                    marker="o", capsize=3, label=row)
    if log_x:
        ax.set_xscale("log")
        xs = sorted({float(x) for curve in result["curves"].values() for x in curve})
        ax.set_xticks(xs, [f"{x:g}" for x in xs])
        ax.minorticks_off()
    seeds = max(p["seed"] for p in result["points"]) + 1
    ax.set_xlabel(xlabel)
    ax.set_ylabel("New Graph deg/s (zero-shot)")
    ax.set_title(f"{title} ({seeds} seed(s))")
    ax.axhline(0, color="black", linewidth=0.6)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def dataset_size(config: ExperimentConfig, progress: bool = True) -> dict:
    """Fig. 5: New Graph deg/s against the number of train hands (nested sets, ``size_order``), one
    budget for every run; the run on every train hand is Table 1's (same folder). Writes
    dataset_size.json (``points`` per run, ``curves`` row -> hands -> [mean, std] over seeds) and .png."""
    out = Path(config.out)
    split = splits(config)
    hands = scored(config, split)["new_graph"]
    order = size_order(split["train"])
    too_many = [n for n in config.sizes if n > len(order)]
    if too_many or not config.sizes:
        raise ExperimentError(f"sizes {too_many or '(none)'}: the split set has {len(order)} train hands")
    episode_hands = check_dataset(config.dataset)[0].episodes  # hand id of each episode, read once
    jobs = [(n, row, seed) for seed in range(config.seeds) for n in sorted(config.sizes) for row in config.rows]
    bar = tqdm(total=len(jobs) * len(hands), desc="dataset-size hands scored", unit="hand",
               disable=None if progress else True)
    points = []
    for n, row, seed in jobs:
        every = n == len(order)
        train = split["train"] if every else order[:n]
        folder = run_folder(out, row, seed, None if every else f"{n}hands")
        bar.set_postfix_str(f"training {row} seed {seed} on {n} hand(s)")
        episodes = None if every else [i for i, h in enumerate(episode_hands) if h in train]
        points.append({"hands": n, "train_hands": train}
                      | _new_graph_point(config, row, seed, folder, train, episodes, None, hands, bar))
    bar.close()
    result = {"curves": _curves(points, "hands", sorted(config.sizes), config.rows, str), "points": points,
              "order": order, "new_graph_hands": hands,
              "command": _command("dataset-size", config, ["--rows", *config.rows, "--sizes",
                                                           *map(str, config.sizes)]),
              "protocol": config.protocol(), "config": asdict(config)}
    write_atomic(out / "dataset_size.json", json.dumps(result, indent=1))
    plot_curves(result, out / "dataset_size.png", "train hands", "Fig. 5 at CPU scale: training-set size")
    return result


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


def data_hours(config: ExperimentConfig, progress: bool = True) -> dict:
    """New Graph deg/s against demo hours per train hand (each hand's leading episodes, nested, counted
    as ``demos collect --hours`` counts them), one budget for every run: how many hours to collect. The
    run on the whole dataset is Table 1's (same folder). Writes data_hours.json (``points`` per run,
    ``curves`` row -> hours -> [mean, std]) and .png."""
    out = Path(config.out)
    split = splits(config)
    hands = scored(config, split)["new_graph"]
    embodiments, lengths = check_dataset(config.dataset)
    jobs = [(h, row, seed) for seed in range(config.seeds) for h in sorted(config.hours) for row in config.rows]
    bar = tqdm(total=len(jobs) * len(hands), desc="data-hours hands scored", unit="hand",
               disable=None if progress else True)
    points = []
    for hours, row, seed in jobs:
        episodes = leading_episodes(embodiments.episodes, split["train"], hours)
        every = len(episodes) == len(lengths)
        folder = run_folder(out, row, seed, None if every else f"{hours:g}h")
        bar.set_postfix_str(f"training {row} seed {seed} on {hours:g} h per hand")
        points.append({"hours_per_hand": hours, "frames": sum(lengths[i] for i in episodes)}
                      | _new_graph_point(config, row, seed, folder, split["train"], None if every else episodes,
                                         None if every else {"hours_per_hand": hours}, hands, bar))
    bar.close()
    result = {"curves": _curves(points, "hours_per_hand", sorted(config.hours), config.rows, lambda h: f"{h:g}"),
              "points": points, "train_hands": split["train"], "new_graph_hands": hands,
              "samples_per_run": config.steps * config.batch_size,
              "command": _command("data-hours", config, ["--rows", *config.rows, "--hours", *map(str, config.hours)]),
              "protocol": config.protocol(), "config": asdict(config)}
    write_atomic(out / "data_hours.json", json.dumps(result, indent=1))
    plot_curves(result, out / "data_hours.png", f"demo hours per train hand ({len(split['train'])} hands)",
                f"Data hours at {result['samples_per_run'] // 1000}k samples per run", log_x=True)
    return result
