#!/usr/bin/env python
"""Collect the student-on-training-hands runs (scripts/bc_milestone.sh, scripts/dagger_rounds.sh) into
docs/results/bc_milestone.json and a picture: per train hand, the experts' deg/s, and each student's
deg/s while it drove the hand (a DAgger round's collection = 18 episodes of 20 s per hand, randomised),
beside the experts' own clean collection (36 episodes per hand, same protocol).

    .venv/bin/python scripts/bc_milestone_report.py [--runs outputs/milestone] [--out docs/results]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from lerobot_get.experts.policy import list_experts


def deg_per_s_by_hand(path: Path) -> dict[str, float]:
    """Each hand's deg/s in a collection summary (``demos collect`` JSON)."""
    return {h: s["deg_per_s"] for h, s in json.loads(path.read_text())["hands"].items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", default="outputs/milestone")
    parser.add_argument("--out", default="docs/results")
    args = parser.parse_args()
    runs, out = Path(args.runs), Path(args.out)
    experts = {r["hand"]: r["deg_per_s"] for r in list_experts()}
    result = {"experts_manifest": {}, "students_driving": {}, "eval": {}}
    demos = {"clean demos (expert)": Path("outputs/demos_train_0.2h.json"),
             "DART 0.2 demos (noisy expert)": runs / "demos_dart0.2.json"}
    for name, path in demos.items():
        if path.exists():
            result["students_driving"][name] = deg_per_s_by_hand(path)
    for path in sorted((runs / "dagger").glob("round*_collect.json")):
        r = int(path.name.removeprefix("round").split("_")[0])
        label = "DART student" if r == 1 else f"after {r - 1} DAgger round{'s' * (r > 2)}"
        result["students_driving"][label] = deg_per_s_by_hand(path)
    hands = sorted(next(iter(result["students_driving"].values())))
    result["experts_manifest"] = {h: experts[h] for h in hands}  # the paper's protocol, 100 envs x 25 s
    for folder in (runs, runs / "dagger", runs / "same_data"):
        for path in sorted(folder.glob("eval_*.json")):
            e = json.loads(path.read_text())
            name = path.stem if folder == runs else f"{folder.name}/{path.stem}"
            result["eval"][name] = {k: e[k] for k in ("hand", "deg_per_s", "drops_per_min", "envs", "steps", "policy")}
    for label, scores in result["students_driving"].items():
        scores["mean"] = round(float(np.mean([scores[h] for h in hands])), 2)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bc_milestone.json").write_text(json.dumps(result, indent=1))

    # the reference is the experts under the same protocol: their own clean collection
    labels = ["clean demos (expert)", *[k for k in result["students_driving"] if "demos" not in k]]
    values = [result["students_driving"][k] for k in labels]
    fig, ax = plt.subplots(figsize=(10, 4.2))
    width = 0.8 / len(labels)
    x = np.arange(len(hands))
    colours = plt.cm.viridis(np.linspace(0.15, 0.9, len(labels) - 1))
    for i, (label, scores) in enumerate(zip(labels, values, strict=True)):
        colour = "#999999" if i == 0 else colours[i - 1]
        mean = np.mean([scores[h] for h in hands])
        ax.bar(x + (i - (len(labels) - 1) / 2) * width, [scores[h] for h in hands], width, color=colour,
               label=f"{label} (mean {mean:.1f})")
    ax.set_xticks(x, hands)
    ax.set_xlabel("training hand")
    ax.set_ylabel("cube yaw rate (deg/s)")
    ax.set_title("GET (small) students on the 10 training hands, while driving them (18 × 20 s episodes per hand)")
    ax.legend(fontsize=8, ncol=len(labels), loc="upper center", bbox_to_anchor=(0.5, -0.14))
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "bc_milestone.png", dpi=110)
    print(json.dumps({k: v["mean"] for k, v in result["students_driving"].items()}))


if __name__ == "__main__":
    main()
