"""Zero-shot scores of trained checkpoints beside the shipped experts (``lerobot-get experiment
zero-shot``), Table 1's protocol and layout without the training."""

from __future__ import annotations

from pathlib import Path

from tqdm import tqdm

from lerobot_get.eval.report import EXPERTS_ROW, write_table
from lerobot_get.eval.runs import ExperimentConfig, ExperimentError, evaluate_hands, read_json, scored
from lerobot_get.experts.policy import list_experts
from lerobot_get.hands import split_set
from lerobot_get.paths import SHIPPED_EXPERTS


def trained_hands(checkpoint: Path) -> list[str] | None:
    """The hands a ``lerobot-train`` checkpoint learned from: the episodes of its ``train_config.json``
    dataset (``--dataset.episodes`` when given), read from that dataset's embodiments; None when the
    dataset is not on this machine. A fine-tune counts its own dataset only (a DAgger aggregate holds
    the earlier data too)."""
    from lerobot_get.datasets.embodiments import EMBODIMENTS_FILE, read_embodiments

    train_config = read_json(checkpoint / "train_config.json")
    dataset = (train_config or {}).get("dataset") or {}
    if not dataset.get("root") or not (Path(dataset["root"]) / EMBODIMENTS_FILE).exists():
        return None
    episodes = read_embodiments(dataset["root"]).episodes
    return sorted({episodes[i] for i in (dataset.get("episodes") or range(len(episodes)))})


def zero_shot(policies: dict[str, str], out: str | Path, split_set_name: str = "cpu_scale",
              hands_per_category: int | None = 2, envs: int = 32, eval_steps: int = 400, threads: int = 2,
              progress: bool = True, ray: str | None = None) -> dict:
    """Trained checkpoints (name -> ``pretrained_model`` folder) and the shipped experts, scored like
    Table 1 on the first ``hands_per_category`` hands of each category; zero_shot.{json,md,png} in ``out``.
    Training (and so New Geo, their extensions) is the split set's train hands with a shipped expert
    that every policy learned from (:func:`trained_hands`; all of them where no dataset is on this machine).

    Args:
        policies: row name (e.g. GET, ET) -> checkpoint folder; the names GET, ET and ET+DFS get the ratio line.
        hands_per_category: None for every hand.
        envs, eval_steps: the protocol per hand (control steps at 20 Hz).
        ray: score each batch of hands as a Ray task (:func:`~lerobot_get.jobs.run_jobs`)."""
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
    shown = scored(config, split)
    hands = [h for hands in shown.values() for h in hands]
    expert_hands = [e["hand"] for e in experts if e["hand"] in hands]
    bar = tqdm(total=len(policies) * len(hands) + len(expert_hands), desc="zero-shot hands scored", unit="hand",
               disable=None if progress else True)
    per_run = {EXPERTS_ROW: {0: evaluate_hands("expert:", expert_hands, out / "experts" / "eval.json",
                                               config.protocol(), threads, bar, ray)}}
    for name, path in policies.items():
        bar.set_postfix_str(name)
        per_run[name] = {0: evaluate_hands(f"get:{path}", hands, out / name.replace("+", "_") / "eval.json",
                                           config.protocol(), threads, bar, ray)}
    bar.close()
    settings = {"policies": {k: str(v) for k, v in policies.items()}, "hands_per_category": hands_per_category,
                "trained_on": seen}
    command = " ".join(["lerobot-get", "experiment", "zero-shot", *(f"--policy {k}={v}" for k, v in policies.items()),
                        "--out", str(out), "--split-set", split_set_name, "--envs", str(envs), "--eval-steps",
                        str(eval_steps)] + (["--hands-per-category", str(hands_per_category)]
                                            if hands_per_category else []))
    return write_table(out, "zero_shot", per_run, split, shown, config.protocol(), settings, split_set_name, command)
