"""``lerobot-get bench distill``: the distillation loop's three costs against the simulator's own rate.

For the same hands, envs and control steps: the simulator alone (a zero policy, one call per hand),
scoring a GET checkpoint the batched way (every hand's envs stepped together, one ``select_action``
per control step) and one hand at a time (the way before batching), DAgger collection (the student
drives, the experts label, LeRobot writes), and GET's training rate against the plain
``nn.TransformerEncoder`` reference. Timings are wall time on this machine: compare them only as the
ratios of one run, beside the CPU flags it records.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from lerobot_get.bench.policy import bench_preset
from lerobot_get.conventions import FPS
from lerobot_get.machine import cpu_flags, cpu_model


def _rate(control_steps: int, start: float) -> float:
    return round(control_steps / (time.perf_counter() - start), 1)


def bench_distill(policy: str | Path, hands: list[str], envs: int = 32, steps: int = 100, threads: int = 2,
                  train_seconds: float = 10.0, experts: str | Path | None = None) -> dict:
    """The benchmark's result, in the shape ``docs/results/bench_distill_*.json`` keeps.

    Args:
        policy: a GET ``pretrained_model`` folder (the student that is scored and drives).
        hands: hand ids, scored together; collection uses those with an expert.
        envs, steps: envs per hand and control steps (20 Hz) for the simulator-only and scoring runs.
        train_seconds: measuring time per training configuration.
    """
    from lerobot_get.datasets.collect import CollectConfig, collect
    from lerobot_get.eval.sim_policy import hands_policy_factory, policy_factory
    from lerobot_get.hands import get_hand
    from lerobot_get.paths import SHIPPED_EXPERTS
    from lerobot_get.sim.evaluate import BASELINES, PerHand, evaluate, evaluate_many

    family = [get_hand(h) for h in hands]
    work = len(family) * envs * steps
    protocol = {"envs": envs, "steps": steps, "threads": threads, "progress": False}
    for hand in family:  # grasp caches made outside the timings
        evaluate(hand, BASELINES["zero"], envs=1, steps=4, threads=threads, progress=False)
    start = time.perf_counter()
    evaluate_many(family, lambda tasks: PerHand(tasks, BASELINES["zero"]), **protocol)
    sim_only = _rate(work, start)
    spec = f"get:{policy}"
    start = time.perf_counter()
    evaluate_many(family, hands_policy_factory(spec), **protocol)
    scoring = _rate(work, start)
    start = time.perf_counter()
    for hand in family:
        evaluate(hand, policy_factory(spec), **protocol)
    one_by_one = _rate(work, start)

    experts = Path(experts or SHIPPED_EXPERTS)
    driven = [h for h in family if (experts / h.id / "policy.pt").exists()]
    # one whole 20 s episode per env, every one written: what a DAgger round does, per hand
    config = CollectConfig(hours=envs * CollectConfig.episode_steps / FPS / 3600, num_envs=envs, threads=threads)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        summary = collect(driven, {h.id: experts / h.id / "policy.pt" for h in driven}, Path(tmp) / "demos", config,
                          progress=False, actor=hands_policy_factory(spec), actor_id="bench")
        collect_s = time.perf_counter() - start
    frames = summary["frames"]
    training = {"small": {f"batch_{b}": bench_preset("small", b, train_seconds) for b in (64, 256)},
                "paper": {"batch_256": bench_preset("paper", 256, train_seconds)}}
    for preset in training.values():
        for row in preset.values():
            row["samples_per_s"] = row["train_samples_per_s"]
    return {"cpu_model": cpu_model(), "cpu_flags": cpu_flags(), "threads": threads, "policy": str(policy),
            "hands": [h.id for h in family], "envs": envs, "steps": steps, "sim_only_steps_per_s": sim_only,
            "scoring": {"steps_per_s": scoring, "ratio_to_sim": round(scoring / sim_only, 3)},
            "scoring_one_hand_at_a_time": {"steps_per_s": one_by_one, "ratio_to_sim": round(one_by_one / sim_only, 3)},
            "collection": {"steps_per_s": round(frames / collect_s, 1),
                           "ratio_to_sim": round(frames / collect_s / sim_only, 3),
                           # the rollouts alone (student + experts + simulator), without LeRobot's writer
                           "rollout_steps_per_s": round(frames / summary["sim_s"], 1),
                           "rollout_ratio_to_sim": round(frames / summary["sim_s"] / sim_only, 3),
                           "hands": [h.id for h in driven],
                           "frames": frames, "sim_s": summary["sim_s"], "write_s": summary["write_s"],
                           "merge_s": summary["merge_s"]},
            "training": training}
