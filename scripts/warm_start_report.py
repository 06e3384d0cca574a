"""The warm-started farm runs as a markdown table (and JSON with --json): source, the source's gait scored
unchanged at 0 steps, steps and minutes to the first quick evaluation that meets the bar (>= 12 deg/s and
<= 2 drops/min), final scores.

    python scripts/warm_start_report.py outputs/experts [--json]

A run still training (no manifest yet) is listed from its progress.json, marked "in progress".
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from lerobot_get.experts.train import meets_bar
from lerobot_get.hands import get_hand


def runs(root: Path) -> list[dict]:
    rows = []
    for run in sorted(root.glob("*/seed*")):
        manifest, progress = run / "manifest.json", run / "progress.json"
        if manifest.exists():
            m = json.loads(manifest.read_text())
            state = {"curve": m["curve"], "env_steps": m["env_steps"], "wall_s": m["wall_time_s"]}
            source = (m.get("warm_start") or {}).get("hand")
        elif progress.exists():
            m, state = None, json.loads(progress.read_text())
            source = state["identity"].get("warm_start")
        else:
            continue
        if source is None:
            continue
        curve = state["curve"]
        first = next((p for p in curve if meets_bar(p)), None)
        fingers = get_hand(run.parent.name).fingers
        rows.append({
            "hand": run.parent.name, "fingers": " ".join(str(fingers[f]) for f in ("index", "thumb", "middle", "ring")),
            "source": source, "at_0_steps": curve[0]["deg_per_s"] if curve and curve[0]["env_steps"] == 0 else None,
            "steps_to_bar": None if first is None else first["env_steps"],
            "minutes_to_bar": None if first is None else round(first["wall_s"] / 60, 1),
            "env_steps": state["env_steps"], "minutes": round(state["wall_s"] / 60, 1),
            "deg_per_s": m and m["score"]["deg_per_s"], "drops_per_min": m and m["score"]["drops_per_min"],
            "strict_deg_per_s": m and m["strict_score"]["deg_per_s"], "passes": m and m["passes"],
            "finished": m is not None})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", nargs="?", default="outputs/experts")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = runs(Path(args.root))
    if args.json:
        print(json.dumps(rows))
        return
    print("| hand | fingers (I T M R) | from | deg/s at 0 steps | to the bar (M steps, min) | env steps (M) "
          "| min | deg/s | drops/min | strict deg/s | meets the bar |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        to_bar = "–" if r["steps_to_bar"] is None else f"{r['steps_to_bar'] / 1e6:.2f}, {r['minutes_to_bar']}"
        final = (f"{r['deg_per_s']:.2f} | {r['drops_per_min']:.2f} | {r['strict_deg_per_s']:.2f} | "
                 f"{'yes' if r['passes'] else 'no'}") if r["finished"] else "in progress | | |"
        print(f"| {r['hand']} | {r['fingers']} | {r['source']} | {r['at_0_steps']} | {to_bar} "
              f"| {r['env_steps'] / 1e6:.2f} | {r['minutes']} | {final} |")


if __name__ == "__main__":
    main()
