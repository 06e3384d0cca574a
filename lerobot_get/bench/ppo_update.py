"""``lerobot-get bench ppo-update``: the expert trainer's PPO update in fp32 against rsl-rl's bf16 autocast.

The update (512 envs x 24 steps, 5 epochs x 4 mini-batches) is a third of an expert training's wall time,
and ``ExpertConfig.mixed_precision`` turns bf16 on where the CPU multiplies it natively
(docs/experts.md, "The bf16 PPO update"). Each setting gets its own trainer on the same hand and seed;
rounds interleave the settings so that a busy machine slows them alike.
"""

from __future__ import annotations

import contextlib
import statistics
import tempfile
import time
from pathlib import Path

from tqdm import tqdm

from lerobot_get.experts.config import ExpertConfig
from lerobot_get.experts.train import ExpertTraining
from lerobot_get.hands import get_hand
from lerobot_get.machine import cpu_flags, cpu_model, native_bf16

SETTINGS = {"fp32": False, "bf16": True}  # name -> ExpertConfig.mixed_precision


def _timed_trainer(hand, out: Path, config: ExpertConfig, update_s: list[float]) -> ExpertTraining:
    """An ``ExpertTraining`` that appends each PPO update's wall time (s) to ``update_s`` and never
    evaluates, checkpoints or stops on its own (its budget is never reached)."""
    training = ExpertTraining(hand, out, seed=0, config=config, progress=False)
    training.bar, training.iterations = tqdm(disable=True), 10**9
    update = training.runner.alg.update

    def timed():
        start = time.perf_counter()
        out = update()
        update_s.append(time.perf_counter() - start)
        return out

    training.runner.alg.update = timed
    return training


def bench_ppo_update(hand_id: str = "056", rounds: int = 4, iterations: int = 3, threads: int = 1,
                     envs: int = 512) -> dict:
    """Time the PPO update and the whole iteration in fp32 and in bf16, in interleaved rounds.

    Args:
        hand_id: the hand trained (its grasp cache is made if missing).
        rounds: rounds; each runs every setting for ``iterations`` PPO iterations.
        iterations: PPO iterations per setting per round (after one warm-up iteration each).
        threads: torch and MuJoCo threads of each trainer.
        envs: envs per trainer (``ExpertConfig.num_envs``), 24 control steps each per iteration.

    Returns:
        ``hand``, ``threads``, ``envs``, ``rounds``, ``iterations``, the ``cpu``, its ``cpu_flags`` and
        ``native_bf16``, and per setting (``fp32``, ``bf16``) the median ``update_s`` and ``iteration_s``
        (s) and ``update_speedup`` (fp32's update time over the setting's).
    """
    hand = get_hand(hand_id)
    times = {name: {"update_s": [], "iteration_s": []} for name in SETTINGS}
    with tempfile.TemporaryDirectory() as tmp:
        trainings = {}
        try:
            for name, mixed_precision in SETTINGS.items():
                config = ExpertConfig(num_envs=envs, threads=threads, mixed_precision=mixed_precision,
                                      eval_minutes=1e9, checkpoint_minutes=1e9)
                trainings[name] = _timed_trainer(hand, Path(tmp) / name, config, times[name]["update_s"])
            for name, training in trainings.items():  # warm-up: the first update allocates
                with contextlib.redirect_stdout(training.log):
                    training.runner.learn(1)
                times[name]["update_s"].clear()
            for _ in range(rounds):
                for name, training in trainings.items():
                    start = time.perf_counter()
                    with contextlib.redirect_stdout(training.log):
                        training.runner.learn(iterations)
                    times[name]["iteration_s"].append((time.perf_counter() - start) / iterations)
        finally:
            for training in trainings.values():
                training.close()
    fp32 = statistics.median(times["fp32"]["update_s"])
    return {"hand": hand.id, "threads": threads, "envs": envs, "rounds": rounds, "iterations": iterations,
            "cpu": cpu_model(), "cpu_flags": cpu_flags(), "native_bf16": native_bf16(), "settings": {
                name: {"update_s": round(statistics.median(t["update_s"]), 4),
                       "iteration_s": round(statistics.median(t["iteration_s"]), 4),
                       "update_speedup": round(fp32 / statistics.median(t["update_s"]), 3)}
                for name, t in times.items()}}
