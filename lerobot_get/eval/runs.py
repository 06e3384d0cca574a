"""What the experiments share (Table 1, Fig. 5, data-hours, zero-shot, DAgger): one training budget and
evaluation protocol (:class:`ExperimentConfig`), the hands of each category, resumable training runs
(``lerobot-train --policy.type=get`` itself, run as a subprocess: the user's policy, processors,
optimiser and scheduler) and per-hand scores kept with the weights they were measured on.

Everything is resumable: a finished run is skipped, an interrupted one resumes from its last checkpoint
(``--resume``), and each hand's score is kept as soon as it is measured. Layout of ``out``::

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
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lerobot_get.datasets.embodiments import check_dataset
from lerobot_get.errors import ActionError, LerobotGetError
from lerobot_get.experts.policy import list_experts
from lerobot_get.files import file_sha256, write_atomic
from lerobot_get.hands import SPLITS, get_hand, split_set, split_set_names
from lerobot_get.jobs import Job, run_jobs
from lerobot_get.paths import SHIPPED_EXPERTS
from lerobot_get.policies.get.configuration_get import ABLATIONS, PRESETS

DEFAULT_ROWS = ("GET", "ET", "ET+DFS")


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

    def resolved(self) -> ExperimentConfig:
        """This config with absolute ``dataset`` and ``out``, as Ray workers need them (their working
        directory is not the caller's)."""
        return replace(self, dataset=str(Path(self.dataset).resolve()), out=str(Path(self.out).resolve()))

    def protocol(self) -> dict:
        return {"envs": self.envs, "steps": self.eval_steps, "seed": 0, "physics": "fast"}


def splits(config: ExperimentConfig) -> dict[str, list[str]]:
    """The split set's hands for this dataset. Train: the split's train hands that have a shipped expert
    meeting the bar and episodes in the dataset (a dataset hand outside the train split is refused: it
    would leak into the zero-shot categories); validation: the split set's, whatever the dataset holds."""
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
    return split


def scored(config: ExperimentConfig, split: dict[str, list[str]]) -> dict[str, list[str]]:
    """The hands each category is scored on (the first ``hands_per_category``; training uses all), in the
    order of :func:`categories`; a split set without validation hands has no validation category."""
    return {c: split[c][: config.hands_per_category] for c in categories(split)}


def categories(split: dict[str, list[str]]) -> list[str]:
    """The categories a table shows: training, validation (where the split set has it), the three tests."""
    return [c for c in ("train", "validation", *SPLITS[1:]) if split.get(c)]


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


def read_json(path: Path) -> dict | None:
    """A run's JSON file (``run.json``, ``eval.json``), None when absent; a broken one is refused."""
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
    run = read_json(folder / "run.json")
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
    # torch in the child would start one thread per core; beside other jobs (one --threads 1 job per core) the
    # oversubscribed threads spin against each other: ~1 step/s instead of 9-10
    env = os.environ | {"HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": str(config.threads)}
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
                   bar: tqdm | None = None, ray: str | None = None) -> dict:
    """Score ``spec`` (``get:CHECKPOINT``, or ``expert:`` for each hand's own expert) on each hand with
    ``protocol`` (``ExperimentConfig.protocol()``), ``HANDS_PER_BATCH`` hands at a time in one simulation
    (:func:`~lerobot_get.sim.evaluate.evaluate_many`), keeping each batch's results in ``path`` as it finishes.
    ``ray``: run the batches as Ray tasks (:func:`~lerobot_get.jobs.run_jobs`; ``path`` stays on this machine).

    A kept result is reused only while the weights and the hand's grasp pose are the ones it was scored
    with (``weights_sha256``, ``grasp_pose``): another checkpoint under the same name, a re-shipped expert,
    or a hand whose episodes now start around another pose, is scored again. Results kept before these
    were recorded count as scored with the whole thumb's pose, which every hand had until the 3-joint
    thumb got its own."""
    saved = read_json(path) or {"protocol": protocol, "hands": {}}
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
            todo.append(hand_id)
        elif bar is not None:
            bar.update(1)
    if ray is not None and spec.startswith("get:") and Path(spec[4:]).exists():
        spec = f"get:{Path(spec[4:]).resolve()}"  # a worker's working directory is not this one
    batches = [todo[first:first + HANDS_PER_BATCH] for first in range(0, len(todo), HANDS_PER_BATCH)]

    def keep(i: int, results: list[dict]) -> None:
        for hand_id, result in zip(batches[i], results, strict=True):
            saved["hands"][hand_id] = result | stamps[hand_id]
        write_atomic(path, json.dumps(saved, indent=1))

    run_jobs([Job(f"{spec} on hands {' '.join(batch)}", partial(_score_batch, spec, batch, protocol, threads),
                  cpus=threads, units=len(batch)) for batch in batches], ray, bar, keep)
    return {h: saved["hands"][h] for h in hands}


def _score_batch(spec: str, hand_ids: list[str], protocol: dict, threads: int, bar: tqdm | None = None) -> list[dict]:
    """One batch of :func:`evaluate_hands`: ``spec`` on ``hand_ids`` in one simulation; each hand's result
    with the batch's wall time per hand (``eval_s``, s) and size (``batch``)."""
    from lerobot_get.eval.sim_policy import hands_policy_factory
    from lerobot_get.sim.evaluate import evaluate_many

    batch = [get_hand(h) for h in hand_ids]
    start = time.perf_counter()
    try:
        results = evaluate_many(batch, hands_policy_factory(spec), envs=protocol["envs"], steps=protocol["steps"],
                                seed=protocol["seed"], physics=protocol["physics"], threads=threads, progress=False)
    except ActionError as e:
        raise ActionError(f"{spec} on hands {' '.join(hand_ids)}: {e}") from None
    seconds = round((time.perf_counter() - start) / len(batch), 1)  # the batch's wall time, per hand
    if bar is not None:
        bar.update(len(batch))
    return [result | {"eval_s": seconds, "batch": len(batch)} for result in results]


SELECTION = ("each run's checkpoint (one every save_freq steps) with the best mean deg/s on the validation hands, "
             "which no run trains on; the test categories are never read for it")
FINAL = "each run's final checkpoint (no round, epoch or setting chosen by score)"


def best_on_validation(validation_deg_per_s: dict[int, float]) -> int:
    """The chosen key (a checkpoint's step, a DAgger round) of ``validation_deg_per_s`` (key -> mean
    validation deg/s): the best score, the earlier key on a tie."""
    return max(validation_deg_per_s, key=lambda key: (validation_deg_per_s[key], -key))


def select_checkpoint(config: ExperimentConfig, folder: Path, validation: list[str],
                      bar: tqdm | None = None) -> Path:
    """Early stopping by validation: every checkpoint the run at ``folder`` saved (each ``save_freq``
    steps) scored on the ``validation`` hands (held out of training), the one :func:`best_on_validation`
    chosen. Reads the validation hands only; the curve and the choice go to ``folder/selection.json``.
    Returns the chosen ``pretrained_model`` folder."""
    checkpoints = {int(p.name): p / "pretrained_model" for p in (folder / "train" / "checkpoints").iterdir()
                   if p.name.isdigit()}
    curve = {}
    for step, model in sorted(checkpoints.items()):
        scores = evaluate_hands(f"get:{model}", validation, folder / "validation" / f"{model.parent.name}.json",
                                config.protocol(), config.threads, bar)
        curve[step] = [round(score, 3) for score in category_scores(scores, validation)]
    chosen = best_on_validation({step: deg for step, (deg, _) in curve.items()})
    write_atomic(folder / "selection.json", json.dumps({"rule": SELECTION, "validation": validation,
                                                        "curve": curve, "step": chosen}, indent=1))
    return checkpoints[chosen]


def chosen_checkpoint(config: ExperimentConfig, row: str, seed: int, folder: Path, train: list[str],
                      episodes: list[int] | None, subset: dict | None, validation: list[str],
                      bar: tqdm | None = None) -> Path:
    """Train (or resume, or find) one run (:func:`train_run`), then its checkpoint to score: the one
    best on the ``validation`` hands (:func:`select_checkpoint`), or with none the final one."""
    if bar is not None:
        bar.set_postfix_str(f"training {row} {folder.name} (log: {folder / 'train.log'})")
    checkpoint = train_run(config, row, seed, folder, train, episodes, subset)
    if not validation:
        return checkpoint
    if bar is not None:
        bar.set_postfix_str(f"choosing {row} {folder.name}'s checkpoint on validation")
    return select_checkpoint(config, folder, validation, bar)


def category_scores(per_hand: dict, hands: list[str]) -> tuple[float, float] | None:
    """A category's (deg/s, drops/min): the mean over ``hands`` of ``per_hand`` (hand -> score), None when
    none of them is scored."""
    scored = [per_hand[h] for h in hands if h in per_hand]
    if not scored:
        return None
    return float(np.mean([r["deg_per_s"] for r in scored])), float(np.mean([r["drops_per_min"] for r in scored]))


def new_graph_point(config: ExperimentConfig, row: str, seed: int, folder: Path, train: list[str],
                    episodes: list[int] | None, subset: dict | None, hands: list[str], validation: list[str],
                    bar: tqdm | None = None) -> dict:
    """Train (or find) one run on part of the dataset, choose its checkpoint on the ``validation`` hands
    (:func:`chosen_checkpoint`) and score it on the New Graph ``hands``."""
    checkpoint = chosen_checkpoint(config, row, seed, folder, train, episodes, subset, validation, bar)
    scores = evaluate_hands(f"get:{checkpoint}", hands, folder / "eval.json", config.protocol(), config.threads, bar)
    deg, drops = category_scores(scores, hands)
    return {"row": row, "seed": seed, "new_graph": round(deg, 3), "new_graph_drops_per_min": round(drops, 3)}


def hands_scored_per_run(config: ExperimentConfig, hands: list[str], validation: list[str]) -> int:
    """How many hand scores one run costs: ``hands`` once, the ``validation`` hands at each checkpoint
    (what a progress bar counts)."""
    checkpoints = -(-config.steps // config.save_freq)  # one every save_freq steps and the last
    return len(hands) + len(validation) * checkpoints


def command_line(verb: str, config: ExperimentConfig, extra: list[str]) -> str:
    """The CLI line that makes (or resumes) this result: every setting spelt out."""
    return " ".join(["lerobot-get", "experiment", verb, "--dataset", config.dataset, "--out", config.out, "--seeds",
                     str(config.seeds), "--split-set", config.split_set, "--preset", config.preset, "--steps",
                     str(config.steps), "--batch-size", str(config.batch_size), "--lr", str(config.lr), "--envs",
                     str(config.envs), "--eval-steps", str(config.eval_steps), *extra]
                    + (["--hands-per-category", str(config.hands_per_category)] if config.hands_per_category else []))
