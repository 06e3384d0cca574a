"""Add ``strict_score`` (the paper's protocol under strict physics) to shipped expert manifests that lack it.

Experts trained since the farm scored both physics write it themselves; this fills it in for the older
ones, with the same call. Resumable: a manifest that has it is skipped.

    python scripts/strict_scores.py [--root checkpoints/experts] [--threads 2]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from lerobot_get.experts.train import ExpertConfig, score_expert
from lerobot_get.files import write_atomic
from lerobot_get.hands import get_hand
from lerobot_get.paths import SHIPPED_EXPERTS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=str(SHIPPED_EXPERTS))
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    for path in sorted(Path(args.root).glob("*/manifest.json")):
        manifest = json.loads(path.read_text())
        if manifest.get("strict_score"):
            continue
        hand = get_hand(manifest["hand"])
        score = score_expert(hand, path.with_name("policy.pt"), "strict", ExpertConfig(threads=args.threads), False)
        manifest["strict_score"] = score
        write_atomic(path, json.dumps(manifest, indent=1) + "\n")
        fast = manifest["score"]["deg_per_s"]
        print(f"{hand.id}: {fast:.2f} deg/s fast, {score['deg_per_s']:.2f} strict", flush=True)


if __name__ == "__main__":
    main()
