"""Shared cube models against private copies, on the task's own batch, as JSON.

Both arms step the same ``CubeRotation`` batch with the expert trainer's randomisation (same grasps,
same pooled cubes, same PD targets): "shared" as the task builds it (envs holding the same cube step
one ``MjModel``), "private" with every env given its own copy of its model, as training did before
session 8. The arms alternate, each a ratio to the raw single-thread ``mj_step`` rate measured in
slices between its own batched ones (``sim.bench.batch_ratio``).

    python scripts/bench_cube_sharing.py [--hand 001] [--envs 256] [--rounds 5] [--seconds 2]
"""

from __future__ import annotations

import argparse
import copy
import json
from contextlib import closing

import numpy as np

from lerobot_get.hands import get_hand
from lerobot_get.machine import cpu_flags
from lerobot_get.sim.bench import batch_ratio
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.task import TRAINING_CUBES_PER_SCALE, CubeRotation, Randomization, TaskConfig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hand", default="001")
    parser.add_argument("--envs", type=int, default=256)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=2.0)
    args = parser.parse_args()

    hand = get_hand(args.hand)
    grasps = load_grasps(hand, "fast", progress=False)
    config = TaskConfig(randomization=Randomization(cubes_per_scale=TRAINING_CUBES_PER_SCALE))  # the trainer's
    result = {"hand": hand.id, "envs": args.envs, "cpu_flags": cpu_flags(), "arms": {}}
    for threads in args.threads:
        with closing(CubeRotation(hand, grasps, args.envs, config, seed=0, threads=threads)) as task:
            shared = list(task.sim.models)
            private = [copy.copy(m) for m in shared]
            ratios = {"shared": [], "private": []}
            for _ in range(args.rounds):
                for arm, models in (("shared", shared), ("private", private)):
                    task.sim.models = models
                    ratios[arm].append(batch_ratio(task, threads, args.seconds)["ratio"])
            result["arms"][f"{threads}_threads"] = {
                "distinct_models": {"shared": len({id(m) for m in shared}), "private": len(private)},
                "ratio_median": {arm: float(np.median(r)) for arm, r in ratios.items()},
                "ratios": ratios,
            }
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
