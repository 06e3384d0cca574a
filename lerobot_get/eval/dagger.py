"""DAgger for GET (``lerobot-get experiment dagger``): a student distilled from the train experts, then
rounds of "the student drives every training hand, each hand's expert labels every frame, the
aggregate fine-tunes the student through ``lerobot-train``". Every round's checkpoint is kept and
scored on the validation hands (held out of training; the round is chosen on them) and, reported
only, on the test categories. Layout of ``out``::

    dagger.json, dagger.png       per round: validation and reported scores, the training hands' score
                                  while the student drove them, wall times; ``selected``: the chosen round
    round0/                       the starting student: ``student`` given, or trained on ``dataset``; either
                                  way ``dataset`` is the base every round's aggregate grows from
    round<r>/demos/               round r's data (the round r-1 student drives, the experts label)
    round<r>/aggregate/           the data so far (round r-1's aggregate + round r's demos)
    round<r>/train/               lerobot-train's output_dir (fine-tune of round r-1's student)
    round<r>/eval.json            per-hand scores of round r's student (validation + reported)

Resumable piece by piece: a finished piece is skipped, a half-written dataset is redone from its own
seed, an interrupted training resumes from its last checkpoint; a folder made with other settings is
refused.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from lerobot_get.datasets.embodiments import EMBODIMENTS_FILE, check_dataset
from lerobot_get.errors import LerobotGetError
from lerobot_get.eval.runs import ExperimentConfig, best_on_validation, check_policy_args, evaluate_hands, train_run
from lerobot_get.experts.policy import list_experts
from lerobot_get.files import file_sha256, write_atomic
from lerobot_get.hands import SPLITS, get_hand, split_set
from lerobot_get.paths import SHIPPED_EXPERTS
from lerobot_get.policies.get.configuration_get import ABLATIONS


class DaggerError(LerobotGetError):
    """A DAgger experiment that cannot start or go on."""


@dataclass
class DaggerConfig:
    """One DAgger run: its hands, its budget per round, the scoring protocol."""

    out: str
    dataset: str                         # demos of the train hands: round 0's data, every aggregate's base
    student: str | None = None           # a pretrained_model trained on them as round 0 (default: train it here)
    split_set: str = "paper"             # train and validation hands, and the reported categories
    hands: tuple[str, ...] = ()          # train hands (default: the split set's); never a validation hand
    experts: str = str(SHIPPED_EXPERTS)  # <hand>/policy.pt that label every frame
    rounds: int = 3
    hours: float = 0.1                   # per training hand per round, driven by the student
    collect_envs: int = 18
    row: str = "GET"                     # round 0's ablation flags (configuration_get.ABLATIONS)
    policy_args: tuple[str, ...] = ()    # more lerobot-train flags for round 0, e.g. a regulariser
    preset: str = "small"
    first_steps: int = 4000              # lerobot-train steps of round 0 (when trained here)
    steps: int = 2500                    # lerobot-train steps of each round's fine-tune
    batch_size: int = 64
    lr: float = 5e-4
    seed: int = 0
    envs: int = 32                       # scoring: envs x control steps per hand, seed 0 (Table 1's protocol)
    eval_steps: int = 400
    report: tuple[str, ...] = ("new_graph",)  # test categories scored each round, never used for a choice
    threads: int = 2

    def __post_init__(self):
        self.hands, self.policy_args, self.report = tuple(self.hands), tuple(self.policy_args), tuple(self.report)
        if self.row not in ABLATIONS:
            raise ValueError(f"row {self.row!r} unknown: choose from {', '.join(ABLATIONS)}")
        if min(self.rounds + 1, self.collect_envs, self.first_steps, self.steps, self.batch_size, self.envs,
               self.threads) < 1 or self.hours <= 0 or self.lr <= 0 or self.seed < 0 or self.eval_steps <= 3:
            raise ValueError(f"rounds must be >= 0, hours and lr > 0, seed >= 0, eval_steps > 3 and collect_envs, "
                             f"first_steps, steps, batch_size, envs, threads >= 1; got {asdict(self)}")
        check_policy_args(self.policy_args)
        unknown = [c for c in self.report if c not in SPLITS]
        if unknown:
            raise ValueError(f"report categories {unknown} unknown: choose from {', '.join(SPLITS)}")


def dagger_splits(config: DaggerConfig) -> dict[str, list[str]]:
    """train (the hands that are driven and trained on), validation, and the reported categories.

    A validation hand asked for as a train hand is refused: it would make the choice of round meaningless."""
    passing = [e["hand"] for e in list_experts(Path(config.experts)) if e["passes"]]
    split = split_set(config.split_set, passing)
    validation = split["validation"]
    if not validation:
        raise DaggerError(f"split set {config.split_set!r} has no validation hands: DAgger chooses its round on them")
    train = list(config.hands) or split["train"]
    leaked = sorted(set(train) & set(validation))
    if leaked:
        raise DaggerError(f"hands {leaked} are validation hands of split set {config.split_set!r}; "
                          "they are never trained on")
    missing = [h for h in train if not (Path(config.experts) / h / "policy.pt").exists()]
    if missing:
        raise DaggerError(f"no expert in {config.experts} for train hands {missing}")
    return {"train": train, "validation": validation, **{c: split[c] for c in config.report}}


def _round_dir(out: Path, r: int) -> Path:
    return out / f"round{r}"


def _experiment_config(config: DaggerConfig, dataset: Path, steps: int):
    return ExperimentConfig(dataset=str(dataset), out=config.out, rows=(config.row,), seeds=1,
                            split_set=config.split_set, preset=config.preset, steps=steps,
                            batch_size=config.batch_size, lr=config.lr, save_freq=steps, envs=config.envs,
                            eval_steps=config.eval_steps, threads=config.threads, policy_args=config.policy_args)


def _check_no_validation(dataset: Path, validation: list[str]) -> None:
    """The guard every training set passes: no episode of a validation hand."""
    hands = set(check_dataset(dataset)[0].episodes)
    leaked = sorted(hands & set(validation))
    if leaked:
        raise DaggerError(f"{dataset} holds episodes of validation hands {leaked}; they are never trained on")


def _collect_round(config: DaggerConfig, r: int, student: Path, train: list[str]) -> dict:
    """Round r's data: ``student`` drives every training hand, the experts label; returns the summary
    (its per-hand deg/s is the student's score on the training hands, as driven)."""
    from lerobot_get.datasets.collect import CollectConfig, collect
    from lerobot_get.eval.sim_policy import hands_policy_factory

    folder = _round_dir(Path(config.out), r)
    summary_path = folder / "collect.json"
    if summary_path.exists():
        return json.loads(summary_path.read_text())
    demos = folder / "demos"
    if demos.exists() and not (demos / EMBODIMENTS_FILE).exists():
        shutil.rmtree(demos)  # written by collect's last step, the merge of its parts: redo that from the parts
    hands = [get_hand(h) for h in train]
    experts = {h: Path(config.experts) / h / "policy.pt" for h in train}
    collect_config = CollectConfig(hours=config.hours, num_envs=config.collect_envs, seed=config.seed * 1000 + r,
                                   threads=config.threads)
    start = time.perf_counter()
    summary = collect(hands, experts, demos, collect_config, repo_id=f"local/dagger_round{r}", progress=False,
                      actor=hands_policy_factory(f"get:{student}"), actor_id=file_sha256(student / "model.safetensors"))
    summary["wall_s"] = round(time.perf_counter() - start, 1)
    write_atomic(summary_path, json.dumps(summary, indent=1))
    return summary


def _aggregate(previous: Path, demos: Path, out: Path) -> Path:
    from lerobot_get.datasets.merge import merge_demos

    if not (out / EMBODIMENTS_FILE).exists():
        shutil.rmtree(out, ignore_errors=True)
        merge_demos([previous, demos], out, repo_id=f"local/{out.parent.name}_{out.name}")
    return out


def _score(config: DaggerConfig, r: int, student: Path, split: dict[str, list[str]]) -> dict:
    hands = [h for c in ("validation", *config.report) for h in split[c]]
    protocol = {"envs": config.envs, "steps": config.eval_steps, "seed": 0, "physics": "fast"}
    return evaluate_hands(f"get:{student}", hands, _round_dir(Path(config.out), r) / "eval.json", protocol,
                          config.threads)


def _category_means(per_hand: dict, split: dict[str, list[str]], categories) -> dict:
    return {c: {"deg_per_s": round(float(np.mean([per_hand[h]["deg_per_s"] for h in split[c]])), 3),
                "drops_per_min": round(float(np.mean([per_hand[h]["drops_per_min"] for h in split[c]])), 3)}
            for c in categories}


def dagger(config: DaggerConfig, progress: bool = True) -> dict:
    """Run (or resume) every round; write dagger.json and dagger.png; returns the result.

    ``selected`` is the round whose student has the best mean validation deg/s; the reported categories
    are never read for that choice."""
    out = Path(config.out)
    split = dagger_splits(config)
    train, validation = split["train"], split["validation"]
    settings = json.loads(json.dumps(asdict(config) | {"train": train, "validation": validation}))  # as stored
    settings_path = out / "settings.json"
    if settings_path.exists():
        before = json.loads(settings_path.read_text())
        changed = sorted(k for k in settings.keys() | before.keys()
                         if k != "rounds" and before.get(k) != settings.get(k))
        if changed:
            raise DaggerError(f"{out} holds a DAgger run with other settings ({', '.join(changed)} differ); "
                              "use another --out (only --rounds may grow)")
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(settings_path, json.dumps(settings, indent=1))

    rounds = []
    dataset = Path(config.dataset)
    _check_no_validation(dataset, validation)
    if config.student is not None:
        student = Path(config.student)
    else:
        student = train_run(_experiment_config(config, dataset, config.first_steps), config.row, config.seed,
                            _round_dir(out, 0), train, None)
    for r in range(config.rounds + 1):
        if r > 0:
            summary = _collect_round(config, r, student, train)
            rounds[-1]["train_driven"] = {"deg_per_s": round(float(np.mean(
                [summary["hands"][h]["deg_per_s"] for h in train if "deg_per_s" in summary["hands"][h]])), 3),
                "per_hand": {h: summary["hands"][h].get("deg_per_s") for h in train}}
            demos = _round_dir(out, r) / "demos"
            dataset = _aggregate(dataset, demos, _round_dir(out, r) / "aggregate")
            _check_no_validation(dataset, validation)
            student = train_run(_experiment_config(config, dataset, config.steps), config.row, config.seed,
                                _round_dir(out, r), train, None, init=student)
            rounds[-1]["collect_s"] = summary["wall_s"]
        per_hand = _score(config, r, student, split)
        run = json.loads((_round_dir(out, r) / "run.json").read_text()) if r > 0 or config.student is None else {}
        rounds.append({"round": r, "checkpoint": str(student), "train_s": run.get("train_s"),
                       **_category_means(per_hand, split, ("validation", *config.report)),
                       "per_hand": {h: per_hand[h]["deg_per_s"] for h in per_hand}})
        if progress:
            print(f"round {r}: validation {rounds[-1]['validation']['deg_per_s']:.2f} deg/s"
                  + "".join(f", {c} {rounds[-1][c]['deg_per_s']:.2f}" for c in config.report), flush=True)
        result = _write(out, config, rounds, split, settings)  # after every round: a stopped run keeps its rounds
    return result


SELECTION = ("the round with the best mean validation deg/s (validation hands held out of training); "
             "the reported categories are never read for it")


def _write(out: Path, config: DaggerConfig, rounds: list[dict], split: dict[str, list[str]], settings: dict) -> dict:
    result = {"rounds": rounds, "selected": select_round(rounds), "selection": SELECTION,
              "train": split["train"], "validation": split["validation"], "report": list(config.report),
              "settings": settings,
              "protocol": {"envs": config.envs, "steps": config.eval_steps, "seed": 0, "physics": "fast"}}
    write_atomic(out / "dagger.json", json.dumps(result, indent=1))
    plot_dagger(result, out / "dagger.png")
    return result


def select_round(rounds: list[dict]) -> int:
    """The chosen round: best mean validation deg/s, the earlier on a tie. Reads ``validation`` only."""
    return best_on_validation({r["round"]: r["validation"]["deg_per_s"] for r in rounds})


def plot_dagger(result: dict, path: Path) -> Path:
    """deg/s against round: validation, the reported categories, the training hands as driven."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rounds = result["rounds"]
    x = [r["round"] for r in rounds]
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for category in ("validation", *result["report"]):
        ax.plot(x, [r[category]["deg_per_s"] for r in rounds], marker="o", label=category.replace("_", " "))
    driven = [(r["round"], r["train_driven"]["deg_per_s"]) for r in rounds if "train_driven" in r]
    if driven:
        ax.plot(*zip(*driven), marker="s", linestyle="--", label="training hands (as driven)")
    ax.axvline(result["selected"], color="grey", linewidth=0.8, linestyle=":")
    ax.set_xlabel("DAgger round (0: offline student)")
    ax.set_ylabel("cube rotation (deg/s)")
    ax.set_title(f"DAgger on {len(result['train'])} hands; chosen on {len(result['validation'])} validation hands")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
