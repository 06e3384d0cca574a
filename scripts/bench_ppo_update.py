"""Time the expert trainer's PPO update (512 envs x 24 steps, 5 epochs x 4 mini-batches) in fp32 against
rsl-rl's own bf16 autocast (``use_mixed_precision``) and ``torch.compile`` (``torch_compile_mode``).

The update is a third of a farm job's wall time (py-spy on a running farm, session 9: physics 61%, PPO update
33%). Each setting gets its own trainer on the same hand and seed; rounds interleave the settings so a busy
machine slows them alike. Prints JSON: per setting, the median seconds of one update and of one whole iteration.

    python scripts/bench_ppo_update.py --hand 056 --rounds 4 --iterations 3
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from lerobot_get.experts.train import ExpertConfig, ExpertTraining
from lerobot_get.hands import get_hand
from lerobot_get.machine import cpu_flags

SETTINGS = {"fp32": {"mixed_precision": False}, "bf16": {"mixed_precision": True},
            "compile": {"mixed_precision": False, "compile_mode": "default"}}


@dataclass
class _Config(ExpertConfig):
    compile_mode: str | None = None  # rsl-rl's torch_compile_mode; the trainer does not compile

    def rsl_rl(self) -> dict:
        return super().rsl_rl() | {"torch_compile_mode": self.compile_mode}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hand", default="056")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--iterations", type=int, default=3, help="per setting per round")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    hand = get_hand(args.hand)
    times = {name: {"update_s": [], "iteration_s": []} for name in SETTINGS}
    with tempfile.TemporaryDirectory() as tmp:
        trainings = {}
        for name, extra in SETTINGS.items():
            config = _Config(threads=args.threads, eval_minutes=1e9, checkpoint_minutes=1e9, **extra)
            training = ExpertTraining(hand, Path(tmp) / name, seed=0, config=config, progress=False)
            training.bar, training.iterations = tqdm(disable=True), 10**9  # learn()'s budget, never reached
            update = training.runner.alg.update

            def timed(update=update, name=name):
                start = time.perf_counter()
                out = update()
                times[name]["update_s"].append(time.perf_counter() - start)
                return out

            training.runner.alg.update = timed
            trainings[name] = training
        for name, training in trainings.items():  # warm-up: compile happens in the first update
            with contextlib.redirect_stdout(training.log):
                training.runner.learn(1)
            times[name]["update_s"].clear()
        for r in range(args.rounds):
            for name, training in trainings.items():
                start = time.perf_counter()
                with contextlib.redirect_stdout(training.log):
                    training.runner.learn(args.iterations)
                times[name]["iteration_s"].append((time.perf_counter() - start) / args.iterations)
            print(f"round {r + 1}/{args.rounds}", file=sys.stderr)
        for training in trainings.values():
            training.close()
    fp32 = statistics.median(times["fp32"]["update_s"])
    result = {"hand": hand.id, "threads": args.threads, "rounds": args.rounds, "iterations": args.iterations,
              "cpu_flags": cpu_flags(), "settings": {
                  name: {"update_s": round(statistics.median(t["update_s"]), 4),
                         "iteration_s": round(statistics.median(t["iteration_s"]), 4),
                         "update_speedup": round(fp32 / statistics.median(t["update_s"]), 3)}
                  for name, t in times.items()}}
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
