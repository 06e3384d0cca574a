"""Continue an expert's run with some reward weights scaled (``--scale drop=3``, ``--scale pose=0.3``).

``--scale yaw_rate_clip=0.5`` halves the experts' rewarded yaw-rate bound, 0.5 rad/s, to GET-Zero's 0.25.

A hand's run can pass GET-Zero's speed bar (>= 12 deg/s) and still fail our drop limit (<= 2 drops/min):
144 scored 14.84 deg/s at 3.12 drops/min after 900 iterations; continued with the drop weight x3 it met
the bar (docs/experts.md, session 10). Other hands end below 12 deg/s with drops to spare (141: 10.28 at
0.77 drops/min); a lighter drop penalty did not speed 141 up, a lighter pose penalty is the next lever.
This begins a new run from the old one (``--from``, its ``policy.pt`` with ``manifest.json`` and
``checkpoint.pt`` beside it: actor, action std, critic and optimiser go on whole), with each named term
of the task's ``RewardWeights`` multiplied by its factor, and stops like the farm at the first quick
evaluation at ``--stop-at`` deg/s and <= 2 drops/min. Without ``--from`` it trains from scratch.
Prints the protocol score as JSON; ``--ship`` copies a run that meets the bar the farm's way.

    python scripts/reward_finetune.py --hand 144 --from outputs/experts_s9/144/seed0/policy.pt \
        --out outputs/experts_s10/144_steady/seed0 --scale drop=3 --iterations 400 --threads 1 \
        --ship checkpoints/experts
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import torch

from lerobot_get.experts.farm import replace_expert_folder
from lerobot_get.experts.train import ExpertConfig, meets_bar, train_expert
from lerobot_get.hands import get_hand


def scaled_weights(weights, scales: list[str]) -> dict[str, float]:
    """``{term: value x factor}`` for each ``TERM=FACTOR`` in ``scales`` (a weight, or one of the two bounds
    ``yaw_rate_clip`` and ``cube_linvel_cap``); SystemExit names a bad one."""
    terms = {f.name for f in dataclasses.fields(weights)}
    out = {}
    for item in scales:
        term, _, factor = item.partition("=")
        try:
            value = float(factor)
        except ValueError:
            value = 0.0  # refused below with the rest
        if term not in terms or not value > 0:
            raise SystemExit(f"--scale {item!r}: want TERM=FACTOR with TERM one of {sorted(terms)} and FACTOR > 0")
        out[term] = getattr(weights, term) * value
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hand", required=True)
    parser.add_argument("--from", dest="source", type=Path, help="policy.pt to begin from (none: from scratch)")
    parser.add_argument("--out", type=Path, required=True, help="run folder")
    parser.add_argument("--scale", action="append", required=True, metavar="TERM=FACTOR",
                        help="multiply reward term TERM (drop, pose, torque, cube_linvel, yaw_rate) or bound "
                             "(yaw_rate_clip, cube_linvel_cap) by FACTOR")
    parser.add_argument("--iterations", type=int, default=400)
    parser.add_argument("--stop-at", type=float, default=13.0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--ship", type=Path, help="if the run meets the bar, copy it to SHIP/<hand>/ as the farm does")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    config = ExpertConfig(threads=args.threads)
    reward = dataclasses.replace(config.task.reward, **scaled_weights(config.task.reward, args.scale))
    config = dataclasses.replace(config, task=dataclasses.replace(config.task, reward=reward))
    manifest = train_expert(get_hand(args.hand), args.out, seed=args.seed, iterations=args.iterations,
                            resume=(args.out / "checkpoint.pt").exists(), config=config,
                            warm_start=args.source, stop_at=args.stop_at)
    if args.ship and meets_bar(manifest["score"]):
        replace_expert_folder(args.ship / args.hand, args.out / "policy.pt", manifest)
    print(json.dumps({"hand": args.hand, "reward": dataclasses.asdict(reward), "score": manifest["score"],
                      "passes": manifest["passes"], "env_steps": manifest.get("env_steps")}))


if __name__ == "__main__":
    main()
