"""What two cores give when both step MuJoCo: is the 2-thread batch ratio's shortfall ours or the machine's?

``lerobot-get bench sim`` divides the 2-thread batched rate by 2 x the raw single-thread rate, measured with
the other core idle. If two independent single-thread ``mj_step`` loops, in two processes sharing nothing,
already run slower than one alone (shared caches, memory bandwidth, clock boost, or vCPUs that share a
physical core), that part of the shortfall is the machine's and no change to the batching can recover it.
This measures, in alternating slices on the task's own batch (hand 001, the training cubes, as in the bench):

- ``solo``: one process's raw mj_step/s, the other core idle;
- ``pair``: two processes at once, their mj_step/s summed;
- ``batched``: the ``BatchSim`` control steps/s on 1 and on 2 threads (the same cubes and grasps);
- ``batched_2_processes``: two processes at once, each stepping half as many envs on one thread (what the
  farm's two ``--threads 1`` shards do), their control steps/s summed, beside one such process alone.

and prints JSON with ``pair_over_two_solo`` (the machine's own 2-core scaling), ``two_threads_over_one``
(the batch's in-process thread scaling), ``two_processes_over_one`` (the same batch work split over two
processes instead of two threads: if it scales where the threads do not, the loss is inside the process)
and the batch ratios. Run it on an otherwise idle machine:

    python scripts/bench_core_pair.py --envs 64 256 1024 --seconds 8 --out docs/results/bench_core_pair.json
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
from contextlib import closing
from pathlib import Path

import numpy as np

from lerobot_get.bench.sim import batched_rate, raw_load
from lerobot_get.hands import get_hand
from lerobot_get.machine import cpu_flags, cpu_model
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.step_rate import raw_step_rate
from lerobot_get.sim.task import TRAINING_CUBES_PER_SCALE, CubeRotation, Randomization, TaskConfig


def _worker(rate, args, start, results) -> None:
    start.wait()
    results.put(rate(*args))


def in_processes(rate, args_per_process: list[tuple]) -> float:
    """Summed ``rate(*args)`` of one forked process per item of ``args_per_process``, started together."""
    ctx = mp.get_context("fork")  # the children inherit the compiled models and tasks: nothing to rebuild or pickle
    start, results = ctx.Barrier(len(args_per_process)), ctx.Queue()
    workers = [ctx.Process(target=_worker, args=(rate, args, start, results)) for args in args_per_process]
    for w in workers:
        w.start()
    rates = [results.get() for _ in workers]
    for w in workers:
        w.join()
    return float(sum(rates))


def measure(envs: int, seconds: float, slices: int) -> dict:
    """One batch size: solo, pair and the batch on 1 and on 2 threads (same cubes and grasps), in slices."""
    hand = get_hand("001")
    config = TaskConfig(physics="fast", randomization=Randomization(cubes_per_scale=TRAINING_CUBES_PER_SCALE))
    grasps = load_grasps(hand, "fast", progress=False)
    slice_s = seconds / slices
    with closing(CubeRotation(hand, grasps, envs, config, seed=0, threads=2)) as task, \
            closing(CubeRotation(hand, grasps, envs, config, seed=0, threads=1)) as one_thread, \
            closing(CubeRotation(hand, grasps, envs // 2, config, seed=0, threads=1)) as half_a, \
            closing(CubeRotation(hand, grasps, envs // 2, config, seed=1, threads=1)) as half_b:
        raw_args = (*raw_load(task), task.substeps, slice_s)
        rates = {"solo": [], "pair": [], "batched_1_thread": [], "batched_2_threads": [],
                 "batched_half_1_process": [], "batched_half_2_processes": []}
        for _ in range(slices):
            rates["solo"].append(in_processes(raw_step_rate, [raw_args]))
            rates["pair"].append(in_processes(raw_step_rate, [raw_args, raw_args]))
            rates["batched_1_thread"].append(batched_rate(one_thread, slice_s))
            rates["batched_2_threads"].append(batched_rate(task, slice_s))
            rates["batched_half_1_process"].append(in_processes(batched_rate, [(half_a, slice_s)]))
            rates["batched_half_2_processes"].append(in_processes(batched_rate, [(half_a, slice_s), (half_b, slice_s)]))
        substeps = task.substeps
    solo, pair, one, two, half_one, half_two = (float(np.mean(rates[k])) for k in rates)
    return {"envs": envs, "solo_raw_steps_per_s": round(solo, 1), "pair_raw_steps_per_s": round(pair, 1),
            "control_steps_per_s": {"1_thread": round(one, 1), "2_threads": round(two, 1),
                                    "half_batch_1_process": round(half_one, 1),
                                    "half_batches_2_processes": round(half_two, 1)},
            "pair_over_two_solo": round(pair / (2 * solo), 3),  # the machine's own 2-core scaling
            "ratio_1_thread": round(one * substeps / solo, 3),
            "ratio_2_threads": round(two * substeps / (2 * solo), 3),  # what bench sim reports
            "ratio_2_threads_vs_pair": round(two * substeps / pair, 3),
            "two_threads_over_one": round(two / (2 * one), 3),  # the in-process thread scaling
            "two_processes_over_one": round(half_two / (2 * half_one), 3),  # the same work split over processes
            "slices": {k: [round(x) for x in v] for k, v in rates.items()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[64, 256, 1024])
    parser.add_argument("--seconds", type=float, default=8.0, help="batched stepping per arm; raw runs as long")
    parser.add_argument("--slices", type=int, default=4)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    result = {"hand": "001", "physics": "fast", "cpu": cpu_model(), "cpu_flags": cpu_flags(),
              "runs": [measure(n, args.seconds, args.slices) for n in args.envs]}
    text = json.dumps(result, indent=1)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
