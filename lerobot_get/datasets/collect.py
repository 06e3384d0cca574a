"""Expert demonstrations: deterministic rollouts, domain randomisation on, pushes off (GET-Zero).

Work is split into rounds: ``num_envs`` episodes of one hand simulated together, written as one
small finalised LeRobot dataset (a *part*, under ``<out>.parts/``). A part is complete once its
``meta/embodiments.json`` exists (written last); a re-run skips complete parts, deletes a partial
one and redoes it from its own seed, so a crash loses only the episodes in flight, and a resumed
collection is identical to an uninterrupted one. When every part is there they are merged into
``out`` and the parts removed.
"""

from __future__ import annotations

import json
import math
import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lerobot_get.conventions import FPS, ROBOT_TYPE, TASK_DESCRIPTION, slot_index, to_slots
from lerobot_get.datasets.embodiments import (
    EMBODIMENTS_FILE,
    DemoEmbodiments,
    DemoError,
    write_embodiments,
)
from lerobot_get.datasets.merge import merge_demos
from lerobot_get.datasets.schema import FEATURES, empty_frames
from lerobot_get.experts.policy import ExpertPolicy
from lerobot_get.files import file_sha256, write_atomic
from lerobot_get.hands import Hand, hand_code
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.task import CubeRotation, Randomization, TaskConfig

SETTINGS_FILE = "collection.json"


@dataclass(frozen=True)
class CollectConfig:
    hours: float = 7.0        # of demonstrations per hand at 20 Hz (GET-Zero: ~7 h); full-length episodes
    num_envs: int = 100       # episodes simulated together (one part)
    seed: int = 0
    physics: str = "fast"
    episode_steps: int = 400  # 20 s, as in training and evaluation
    threads: int = 2
    # DART (Laskey et al. 2017): std of Gaussian noise added to the action the hand executes; the
    # recorded action stays the expert's clean one, so the demos show how to recover from small errors
    action_noise: float = 0.0

    def __post_init__(self):
        hours_ok = math.isfinite(self.hours) and self.hours > 0  # inf would overflow the episode count
        if not hours_ok or self.num_envs < 1 or self.seed < 0 or self.threads < 1 or not 0 <= self.action_noise <= 1:
            raise DemoError(f"--hours must be > 0, --envs >= 1, --seed >= 0, --threads >= 1, --action-noise in [0, 1]; "
                            f"got hours {self.hours}, envs {self.num_envs}, seed {self.seed}, threads {self.threads}, "
                            f"action noise {self.action_noise}")

    def episodes(self) -> int:
        return max(1, math.ceil(self.hours * 3600 * FPS / self.episode_steps))

    def rounds(self) -> int:
        return math.ceil(self.episodes() / self.num_envs)


def parts_dir(out: Path) -> Path:
    return out.with_name(out.name + ".parts")


def part_dir(out: Path, hand: Hand, round_index: int) -> Path:
    return parts_dir(out) / hand.id / f"round-{round_index:04d}"


def rollout_round(task: CubeRotation, policy: ExpertPolicy, seed: tuple[int, ...], episodes: int,
                  action_noise: float = 0.0, actor=None) -> tuple[list[dict], dict]:
    """Simulate one round from its own seed; the first ``episodes`` envs' episodes as schema arrays
    (frames up to and including the step that ended each episode), and the round's yaw and drops.

    The recorded action is always the expert's. The hand executes it, or with ``action_noise`` it
    plus N(0, noise²) clipped to [-1, 1] (DART), or with ``actor`` (DAgger: a student, called like
    the expert on the observations, with ``reset(envs)``) the actor's action.
    """
    task.rng = np.random.default_rng(seed)
    noise = np.random.default_rng((*seed, 1))
    task.reset()
    if actor is not None:
        actor.reset(np.arange(task.num_envs))
    n, steps = task.num_envs, task.config.episode_steps
    slots = slot_index(task.hand)
    frames = empty_frames(steps * n)
    view = {k: v.reshape(steps, n, *v.shape[1:]) for k, v in frames.items()}  # (step, env, ...)
    view["observation.joint_mask"][:] = to_slots(np.ones(len(slots)), slots)
    view["observation.hand_index"][:] = hand_code(task.hand.id)
    length = np.full(n, steps)
    alive = np.ones(n, dtype=bool)
    yaw = drops = 0.0
    obs = task.observation()
    for t in range(steps):
        action = policy(obs)
        view["observation.state"][t] = to_slots(task.q, slots)
        view["observation.pd_target"][t] = to_slots(task.target, slots)
        view["observation.phase"][t] = task.phase
        view["action"][t] = to_slots(action, slots)
        if actor is not None:
            action = actor(obs)
        elif action_noise:
            action = np.clip(action + action_noise * noise.standard_normal(action.shape), -1.0, 1.0)
        obs, _, terminated, _, info = task.step(action)
        yaw += info["yaw_step"][alive].sum()
        drops += info["dropped"][alive].sum()
        ended = alive & terminated
        length[ended] = t + 1
        alive &= ~ended
    out = [{k: v[: length[e], e] for k, v in view.items()} for e in range(episodes)]
    return out, {"yaw": float(yaw), "drops": int(drops), "env_seconds": float(length.sum() / FPS)}


def write_part(root: Path, repo_id: str, hands: list[Hand], episodes: list[dict]) -> None:
    """One finalised LeRobot dataset of ``episodes`` (schema arrays), recorded on ``hands`` (one per
    episode); its embodiments file, written last, marks it complete."""
    from lerobot.datasets import LeRobotDataset

    if root.exists():
        shutil.rmtree(root)  # a part left half-written by an interrupted run
    root.parent.mkdir(parents=True, exist_ok=True)
    dataset = LeRobotDataset.create(repo_id=repo_id, fps=FPS, features=FEATURES, root=root, robot_type=ROBOT_TYPE,
                                    use_videos=False)
    try:
        for episode in episodes:
            for t in range(len(episode["action"])):
                dataset.add_frame({k: v[t] for k, v in episode.items()} | {"task": TASK_DESCRIPTION})
            dataset.save_episode()
    finally:
        dataset.finalize()
    write_embodiments(root, DemoEmbodiments.of_episodes(hands))


def _check_settings(out: Path, settings: dict) -> None:
    path = parts_dir(out) / SETTINGS_FILE
    if path.exists():
        before = json.loads(path.read_text())
        if before != settings:
            changed = sorted(k for k in settings.keys() | before.keys() if before.get(k) != settings.get(k))
            raise DemoError(f"{path}: an interrupted collection into {out} used other settings "
                            f"({', '.join(changed)} differ); "
                            f"re-run it with the same ones or delete {parts_dir(out)}")
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, json.dumps(settings, indent=1))


def collect(hands: list[Hand], experts: dict[str, Path], out: str | Path, config: CollectConfig = CollectConfig(),
            repo_id: str | None = None, progress: bool = True, actor=None, actor_id: str | None = None) -> dict:
    """Collect ``config.hours`` of expert demonstrations per hand into the dataset ``out``. Returns a
    summary: frames, episodes, timings (simulation vs writing), bytes per frame, demo deg/s per hand
    (of the hand as it was driven: with ``actor``, the student's score on the round's episodes).

    Args:
        actor: DAgger, optional: ``actor(task)`` gives the policy that drives the hand in ``task``
            (see :func:`rollout_round`); the expert still labels every frame.
        actor_id: what identifies the actor for resuming (e.g. a hash of its weights).
    """
    import datasets

    datasets.disable_progress_bars()  # LeRobot's per-episode table maps; our bar counts episodes
    out = Path(out)
    repo_id = repo_id or f"local/{out.name}"
    if (out / EMBODIMENTS_FILE).exists():
        raise DemoError(f"{out} already holds a finished demo dataset; choose another --out")
    if out.exists():
        raise DemoError(f"{out} exists and is not a finished demo dataset; remove it or choose another --out")
    settings = {"hands": [h.id for h in hands], "config": asdict(config),
                "experts": {h.id: file_sha256(experts[h.id]) for h in hands}, "actor": actor_id}
    _check_settings(out, settings)
    task_config = TaskConfig(physics=config.physics, episode_steps=config.episode_steps,
                             randomization=Randomization(enabled=True, pushes=False))
    total = config.episodes()
    summary = {"hands": {}, "sim_s": 0.0, "write_s": 0.0, "frames_written": 0}
    bar = tqdm(total=total * len(hands), desc="demos", unit="episode", disable=None if progress else True)
    for hand in hands:
        done = [r for r in range(config.rounds()) if (part_dir(out, hand, r) / EMBODIMENTS_FILE).exists()]
        bar.update(min(len(done) * config.num_envs, total))
        todo = [r for r in range(config.rounds()) if r not in done]
        stats = {"yaw": 0.0, "drops": 0, "env_seconds": 0.0, "rounds_resumed": len(done)}
        if todo:
            grasps = load_grasps(hand, config.physics, threads=config.threads, progress=progress)
            task = CubeRotation(hand, grasps, config.num_envs, task_config, seed=config.seed,
                                threads=config.threads, auto_reset=False)
            policy = ExpertPolicy.load(experts[hand.id], config.num_envs, hand)
            driver = actor(task) if actor is not None else None
            try:
                for r in todo:
                    count = min(config.num_envs, total - r * config.num_envs)
                    bar.set_postfix(hand=hand.id, round=r)
                    t0 = time.perf_counter()
                    episodes, round_stats = rollout_round(task, policy, (config.seed, hand_code(hand.id), r), count,
                                                          config.action_noise, driver)
                    t1 = time.perf_counter()
                    write_part(part_dir(out, hand, r), repo_id, [hand] * len(episodes), episodes)
                    summary["sim_s"] += t1 - t0
                    summary["write_s"] += time.perf_counter() - t1
                    summary["frames_written"] += sum(len(e["action"]) for e in episodes)
                    for k in ("yaw", "drops", "env_seconds"):
                        stats[k] += round_stats[k]
                    bar.update(count)
            finally:
                task.close()
        seconds, yaw, drops = stats.pop("env_seconds"), stats.pop("yaw"), stats.pop("drops")
        if seconds:  # demo quality of the rounds simulated now
            stats.update(deg_per_s=round(math.degrees(yaw / seconds), 2),
                         drops_per_min=round(drops / (seconds / 60), 3))
        summary["hands"][hand.id] = stats
    bar.close()
    roots = [part_dir(out, h, r) for h in hands for r in range(config.rounds())]
    t0 = time.perf_counter()
    info = merge_demos(roots, out, repo_id)
    summary["merge_s"] = time.perf_counter() - t0
    shutil.rmtree(parts_dir(out))
    data_bytes = sum(p.stat().st_size for p in (out / "data").rglob("*.parquet"))
    frames = sum(e["length"] for e in info["episodes"])
    write_rate = round(summary["frames_written"] / summary["write_s"]) if summary["write_s"] else None
    summary.update(root=str(out), repo_id=repo_id, episodes=len(info["episodes"]), frames=frames,
                   hours=round(frames / FPS / 3600, 3), data_bytes_per_frame=round(data_bytes / frames, 2),
                   frames_per_s_written=write_rate)
    for k in ("sim_s", "write_s", "merge_s"):
        summary[k] = round(summary[k], 2)
    return summary
