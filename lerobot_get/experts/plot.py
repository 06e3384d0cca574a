"""Learning curves of expert runs (deg/s against wall time and env steps), as one PNG."""

from __future__ import annotations

import io
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from lerobot_get.experts.train import PASS_DEG_PER_S  # noqa: E402
from lerobot_get.hands.errors import HandError  # noqa: E402
from lerobot_get.hands.files import write_atomic  # noqa: E402


def read_curve(run: Path) -> tuple[str, list[dict]]:
    """(label, curve points) of a run folder, from its manifest or, if longer (a run still training, or
    extended past its manifest), its progress file."""
    found = {name: json.loads((run / name).read_text()) for name in ("manifest.json", "progress.json")
             if (run / name).exists()}
    if not found:
        raise HandError(f"{run} is not an expert run folder (no manifest.json or progress.json)")
    data = max(found.values(), key=lambda d: len(d["curve"]))
    who = data.get("identity", data)  # progress.json keeps hand and seed with the run's identity
    reward = who.get("reward") or found.get("manifest.json", {}).get("config", {}).get("task", {}).get("reward")
    clip = f", yaw clip {reward['yaw_rate_clip']:g}" if reward else ""  # the recipe lever that mattered
    return f"hand {who['hand']} seed {who['seed']}{clip}", data["curve"]


def plot_curves(runs: list[Path], out: Path) -> Path:
    fig, (by_time, by_steps) = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for run in runs:
        label, curve = read_curve(Path(run))
        by_time.plot([p["wall_s"] / 60 for p in curve], [p["deg_per_s"] for p in curve], marker=".", label=label)
        by_steps.plot([p["env_steps"] / 1e6 for p in curve], [p["deg_per_s"] for p in curve], marker=".", label=label)
    for ax, xlabel in ((by_time, "training wall time (min)"), (by_steps, "env steps (millions)")):
        ax.axhline(PASS_DEG_PER_S, color="grey", linestyle="--", linewidth=1)
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
    by_time.set_ylabel("cube yaw rate, deterministic eval (deg/s)")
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
