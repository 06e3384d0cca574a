#!/usr/bin/env python
"""Collect the student-on-training-hands runs (scripts/bc_milestone.sh, scripts/dagger_rounds.sh) into
docs/results/bc_milestone.json and a picture: the mean training-hand deg/s of GET and of ET after each
DAgger round (the student's score while it drove every training hand: 18 randomised 20 s episodes per
hand), against the experts' own clean collection under the same protocol, and the per-hand scores of the
last round of each.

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

# student family -> its DAgger folder under --runs, the rounds its first student had already done (the
# 19-hand GET starts from the 10-hand GET after 10 rounds, the 24-hand GET from the 19-hand one after
# 16), its colour in the picture
FAMILIES = {"GET": ("dagger", 0, "tab:blue"), "ET": ("dagger_et", 0, "tab:orange"),
            "GET, 19 hands": ("dagger19", 10, "tab:green"), "GET, 24 hands": ("dagger24", 16, "tab:red")}


def deg_per_s_by_hand(path: Path) -> dict[str, float]:
    """Each hand's deg/s in a collection summary (``demos collect`` JSON)."""
    return {h: s["deg_per_s"] for h, s in json.loads(path.read_text())["hands"].items()}


def rounds_driving(folder: Path, first: int) -> dict[int, dict[str, float]]:
    """DAgger rounds done before each collection -> the student's deg/s per hand while it collected
    (round r's data is driven by the student after first + r - 1 rounds)."""
    return {first + int(p.name.removeprefix("round").split("_")[0]) - 1: deg_per_s_by_hand(p)
            for p in folder.glob("round*_collect.json")}


def round_label(family: str, rounds: int) -> str:
    return f"{family} DART student" if rounds == 0 else f"{family} after {rounds} DAgger round{'s' * (rounds > 1)}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", default="outputs/milestone")
    parser.add_argument("--out", default="docs/results")
    args = parser.parse_args()
    runs, out = Path(args.runs), Path(args.out)
    experts = {r["hand"]: r["deg_per_s"] for r in list_experts()}
    result = {"experts_manifest": {}, "students_driving": {}, "rounds": {}, "eval": {}}
    demos = {"clean demos (expert)": Path("outputs/demos_train_0.2h.json"),
             "DART 0.2 demos (noisy expert)": runs / "demos_dart0.2.json"}
    for name, path in demos.items():
        if path.exists():
            result["students_driving"][name] = deg_per_s_by_hand(path)
    hands = sorted(result["students_driving"]["clean demos (expert)"])
    done = {}  # family -> the rounds of its collections
    for family, (folder, first, _) in FAMILIES.items():
        driving = rounds_driving(runs / folder, first)
        done[family] = sorted(driving)
        for r in done[family]:
            result["students_driving"][round_label(family, r)] = driving[r]
    result["experts_manifest"] = {h: experts[h] for h in hands}  # the paper's protocol, 100 envs x 25 s
    for folder in (runs, *(runs / f for f, _, _ in FAMILIES.values()), runs / "same_data"):
        for path in sorted(folder.glob("eval_*.json")):
            e = json.loads(path.read_text())
            name = path.stem if folder == runs else f"{folder.name}/{path.stem}"
            result["eval"][name] = {k: e[k] for k in ("hand", "deg_per_s", "drops_per_min", "envs", "steps", "policy")}
    for scores in result["students_driving"].values():
        scores["mean"] = round(float(np.mean([scores[h] for h in hands])), 2)
    result["rounds"] = {family: {r: result["students_driving"][round_label(family, r)]["mean"] for r in rounds}
                        for family, rounds in done.items()}
    out.mkdir(parents=True, exist_ok=True)
    (out / "bc_milestone.json").write_text(json.dumps(result, indent=1))
    plot(result, hands, out / "bc_milestone.png")
    expert_mean = result["students_driving"]["clean demos (expert)"]["mean"]
    print(json.dumps(result["rounds"] | {"experts (same protocol)": expert_mean}))


def plot(result: dict, hands: list[str], path: Path) -> None:
    """Left: training-hand mean against DAgger rounds per family; right: per hand, experts and each
    family's last round."""
    expert = result["students_driving"]["clean demos (expert)"]
    fig, (curve, bars) = plt.subplots(1, 2, figsize=(12, 4.4), gridspec_kw={"width_ratios": [1, 1.6]})
    colours = {family: colour for family, (_, _, colour) in FAMILIES.items()}
    for family, means in result["rounds"].items():
        if means:
            curve.plot(list(means), list(means.values()), "o-", color=colours[family], label=family)
    curve.axhline(expert["mean"], color="#555555", label=f"experts ({expert['mean']:.1f})")
    curve.axhline(0.99 * expert["mean"], color="#555555", ls=":", label="99% of the experts (target)")
    curve.set_xlabel("DAgger rounds (0 = offline BC on DART demos)")
    curve.set_ylabel("mean over 10 training hands (deg/s)")
    curve.set_ylim(bottom=0)
    curve.grid(alpha=0.3)
    curve.legend(fontsize=8, loc="lower right")
    series = [("experts", expert, "#999999")]
    for family, means in result["rounds"].items():
        if means:
            label = round_label(family, max(means))
            series.append((label, result["students_driving"][label], colours[family]))
    width = 0.8 / len(series)
    x = np.arange(len(hands))
    for i, (label, scores, colour) in enumerate(series):
        bars.bar(x + (i - (len(series) - 1) / 2) * width, [scores[h] for h in hands], width, color=colour,
                 label=f"{label} (mean {scores['mean']:.1f})")
    bars.set_xticks(x, hands)
    bars.set_xlabel("training hand")
    bars.set_ylabel("cube yaw rate (deg/s)")
    bars.grid(axis="y", alpha=0.3)
    bars.legend(fontsize=8, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    fig.suptitle("Students (small preset) on the training hands while driving them "
                 "(18 × 20 s randomised episodes per hand)")
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")


if __name__ == "__main__":
    main()
