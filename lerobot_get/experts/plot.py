"""Learning curves of expert runs (deg/s against wall time and env steps), as one PNG."""

from __future__ import annotations

import io
import json
from dataclasses import asdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from lerobot_get.errors import ExpertError  # noqa: E402
from lerobot_get.experts.config import changed_training  # noqa: E402
from lerobot_get.experts.train import PASS_DEG_PER_S  # noqa: E402
from lerobot_get.files import write_atomic  # noqa: E402
from lerobot_get.sim.task import RewardWeights  # noqa: E402

_TERM_NAMES = {"yaw_rate_clip": "yaw clip"}


def reward_label(reward: dict) -> str:
    """The reward terms that differ from GET-Zero's (``RewardWeights()``): the recipe levers tried.

    Args:
        reward: a run's reward weights, ``asdict(RewardWeights)`` (as its identity or manifest holds them).

    Returns:
        ``"yaw clip 0.5, drop -30"``-style text, empty when the reward is GET-Zero's.
    """
    getzero = asdict(RewardWeights())
    return ", ".join(f"{_TERM_NAMES.get(name, name)} {value:g}" for name, value in reward.items()
                     if name in getzero and value != getzero[name])


def read_curve(run: Path) -> tuple[str, list[dict]]:
    """A run's learning curve, from its manifest or, if longer (a run still training, or extended past
    its manifest), its progress file.

    Args:
        run: the run folder (``manifest.json`` and/or ``progress.json``).

    Returns:
        (label, points): the legend text (hand, seed, reward and settings changed, warm start, bf16) and
        the curve, each point ``wall_s`` (s), ``env_steps``, ``deg_per_s``, ``drops_per_min``.

    Raises:
        ExpertError: the folder holds neither file.
    """
    found = {name: json.loads((run / name).read_text()) for name in ("manifest.json", "progress.json")
             if (run / name).exists()}
    if not found:
        raise ExpertError(f"{run} is not an expert run folder (no manifest.json or progress.json)")
    data = max(found.values(), key=lambda d: len(d["curve"]))
    who = data.get("identity", data)  # progress.json keeps hand and seed with the run's identity
    config = found.get("manifest.json", {}).get("config", {})
    reward = who.get("reward") or config.get("task", {}).get("reward")
    source = who.get("warm_start")  # progress: the source hand's id; manifest: {"hand", "policy"}
    source = source["hand"] if isinstance(source, dict) else source
    bf16 = config.get("mixed_precision")  # absent from manifests older than the bf16 update: those ran fp32
    training = changed_training(who.get("training") or config)  # progress: the changed ones; manifest: all
    label = ", ".join(filter(None, [f"hand {who['hand']} seed {who['seed']}", reward_label(reward or {}),
                                    *(f"{name} {value}" for name, value in training.items()),
                                    source and f"from {source}", bf16 and "bf16 update"]))
    return label, data["curve"]


def plot_curves(runs: list[Path], out: Path) -> Path:
    """``expert plot``: runs' learning curves side by side, deg/s against wall time (min) and env steps
    (millions), and drops per minute against env steps, with GET-Zero's 12 deg/s bar dashed.

    Args:
        runs: run folders (:func:`read_curve`).
        out: the PNG to write (atomically; its folder is made).

    Returns:
        ``out``, as a Path.
    """
    # Drops beside speed: a policy that flings the cube scores yaw while it falls, then restarts from a grasp.
    fig, (by_time, by_steps, drops) = plt.subplots(1, 3, figsize=(16, 4.5))
    by_steps.sharey(by_time)
    palette = plt.get_cmap("tab10" if len(runs) <= 10 else "tab20")  # tab10 alone repeats from the 11th run
    for k, run in enumerate(runs):
        label, curve = read_curve(Path(run))
        steps = [p["env_steps"] / 1e6 for p in curve]
        style = {"marker": ".", "label": label, "color": palette(k % palette.N)}
        by_time.plot([p["wall_s"] / 60 for p in curve], [p["deg_per_s"] for p in curve], **style)
        by_steps.plot(steps, [p["deg_per_s"] for p in curve], **style)
        drops.plot(steps, [p["drops_per_min"] for p in curve], **style)
    for ax, xlabel in ((by_time, "training wall time (min)"), (by_steps, "env steps (millions)"),
                       (drops, "env steps (millions)")):
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
    for ax in (by_time, by_steps):
        ax.axhline(PASS_DEG_PER_S, color="grey", linestyle="--", linewidth=1)
    by_time.set_ylabel("cube yaw rate, deterministic eval (deg/s)")
    drops.set_ylabel("cube drops per minute, same eval")
    by_steps.legend(loc="lower right", fontsize=8)
    fig.suptitle("Expert learning curves (dashed: GET-Zero's 12 deg/s bar)")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(out, buffer.getvalue())
    return out
