"""What two cores give when both step MuJoCo: is the 2-thread batch ratio's shortfall ours or the machine's?

``lerobot-get bench sim`` divides the 2-thread batched rate by 2 x the raw single-thread rate, measured with
the other core idle. If two independent single-thread ``mj_step`` loops, in two processes sharing nothing,
already run slower than one alone (shared caches, memory bandwidth, clock boost, or vCPUs that share a
physical core), that part of the shortfall is the machine's and no change to the batching can recover it.
This measures, in alternating slices on the task's own batch (hand 001, the training cubes, as in the bench):

- ``solo``: one process's raw mj_step/s, the other core idle;
- ``pair``: two processes at once, their mj_step/s summed;
- ``batched``: the 2-thread ``BatchSim`` control steps/s.

and prints JSON with ``pair_over_two_solo`` (the machine's own 2-core scaling) and the batch ratio against
both references. Run it on an otherwise idle machine:

    python scripts/bench_core_pair.py --envs 256 --seconds 8 --out docs/results/bench_core_pair.json
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
from contextlib import closing
from pathlib import Path

import numpy as np

from lerobot_get.hands import get_hand
from lerobot_get.machine import cpu_flags, cpu_model
from lerobot_get.sim.bench import batched_rate, raw_step_rate
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.task import TRAINING_CUBES_PER_SCALE, CubeRotation, Randomization, TaskConfig


def _raw_worker(args, start, results) -> None:
    start.wait()
    results.put(raw_step_rate(*args))


def raw_in_processes(args: tuple, processes: int) -> float:
    """Summed raw mj_step/s of ``processes`` forked copies of ``raw_step_rate(*args)`` started together."""
    ctx = mp.get_context("fork")  # the children inherit the compiled models: nothing to rebuild or pickle
    start, results = ctx.Barrier(processes), ctx.Queue()
    workers = [ctx.Process(target=_raw_worker, args=(args, start, results)) for _ in range(processes)]
    for w in workers:
        w.start()
    rates = [results.get() for _ in workers]
    for w in workers:
        w.join()
    return float(sum(rates))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=256)
    parser.add_argument("--seconds", type=float, default=8.0, help="batched stepping in all; raw runs as long")
    parser.add_argument("--slices", type=int, default=4)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    hand = get_hand("001")
    config = TaskConfig(physics="fast", randomization=Randomization(cubes_per_scale=TRAINING_CUBES_PER_SCALE))
    with closing(CubeRotation(hand, load_grasps(hand, "fast", progress=False), args.envs, config, seed=0,
                              threads=2)) as task:
        envs = np.unique(np.linspace(0, task.num_envs - 1, 64).astype(int))
        slice_s = args.seconds / args.slices
        raw_args = ([task.sim.models[i] for i in envs], task.sim.state[envs], task.target[envs], task.substeps,
                    slice_s)
        solo, pair, batched = [], [], []
        for _ in range(args.slices):
            solo.append(raw_in_processes(raw_args, 1))
            pair.append(raw_in_processes(raw_args, 2))
            batched.append(batched_rate(task, slice_s))
        substeps = task.substeps
    solo_rate, pair_rate, batched_rate_ = (float(np.mean(x)) for x in (solo, pair, batched))
    result = {"hand": hand.id, "envs": args.envs, "threads": 2, "substeps": substeps,
              "cpu": cpu_model(), "cpu_flags": cpu_flags(),
              "solo_raw_steps_per_s": round(solo_rate, 1), "pair_raw_steps_per_s": round(pair_rate, 1),
              "batched_control_steps_per_s": round(batched_rate_, 1),
              "pair_over_two_solo": round(pair_rate / (2 * solo_rate), 3),
              "ratio_vs_two_solo": round(batched_rate_ * substeps / (2 * solo_rate), 3),
              "ratio_vs_pair": round(batched_rate_ * substeps / pair_rate, 3),
              "slices": {"solo": [round(x) for x in solo], "pair": [round(x) for x in pair],
                         "batched": [round(x) for x in batched]}}
    text = json.dumps(result, indent=1)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
