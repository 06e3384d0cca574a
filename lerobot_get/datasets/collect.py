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
from lerobot_get.errors import ActionError
from lerobot_get.experts.policy import ExpertPolicy
from lerobot_get.files import file_sha256, write_atomic
from lerobot_get.hands import Hand, hand_code
from lerobot_get.sim.evaluate import HandsPolicy
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.task import PD_GAINS_GET_ZERO, CubeRotation, Randomization, TaskConfig

SETTINGS_FILE = "collection.json"


@dataclass(frozen=True)
class CollectConfig:
    """How a demo collection runs (``demos collect``'s flags); bad values are one DemoError naming the flags.

    Args:
        hours: of demonstrations per hand at 20 Hz, counted in full-length episodes (GET-Zero: ~7 h).
        num_envs: episodes simulated together per hand: one round, one part written.
        seed: the collection's seed; each hand's round seed derives from it.
        physics: the simulator's physics, ``"fast"`` (as the experts trained) or ``"strict"``.
        episode_steps: control steps per episode (400 = 20 s; a drop ends an episode early).
        threads: MuJoCo threads.
        action_noise: DART's std of the Gaussian noise on the executed action, in [0, 1] (0: none).
        pd_gains: draw each joint's P and D gain per episode as GET-Zero's demos do (``PD_GAINS_GET_ZERO``:
            P x 0.967-1.033, D x 0.9-1.1); False keeps the gains the experts trained with.
    """

    hours: float = 7.0        # of demonstrations per hand at 20 Hz (GET-Zero: ~7 h); full-length episodes
    num_envs: int = 100       # episodes simulated together (one part)
    seed: int = 0
    physics: str = "fast"
    episode_steps: int = 400  # 20 s, as in training and evaluation
    threads: int = 2
    # DART (Laskey et al. 2017): std of Gaussian noise added to the action the hand executes; the
    # recorded action stays the expert's clean one, so the demos show how to recover from small errors
    action_noise: float = 0.0
    pd_gains: bool = False

    def __post_init__(self):
        hours_ok = math.isfinite(self.hours) and self.hours > 0  # inf would overflow the episode count
        if not hours_ok or self.num_envs < 1 or self.seed < 0 or self.threads < 1 or not 0 <= self.action_noise <= 1:
            raise DemoError(f"--hours must be > 0, --envs >= 1, --seed >= 0, --threads >= 1, --action-noise in [0, 1]; "
                            f"got hours {self.hours}, envs {self.num_envs}, seed {self.seed}, threads {self.threads}, "
                            f"action noise {self.action_noise}")

    def episodes(self) -> int:
        """Episodes per hand.

        Returns:
            ``ceil(hours · 3600 · 20 / episode_steps)``, at least 1.
        """
        return max(1, math.ceil(self.hours * 3600 * FPS / self.episode_steps))

    def rounds(self) -> int:
        """Rounds per hand.

        Returns:
            ``ceil(episodes() / num_envs)``.
        """
        return math.ceil(self.episodes() / self.num_envs)


def parts_dir(out: Path) -> Path:
    """Where a collection into ``out`` keeps its finished parts while it runs.

    Args:
        out: the collection's output dataset folder.

    Returns:
        ``out`` with ``.parts`` appended to its name, beside it.
    """
    return out.with_name(out.name + ".parts")


def part_dir(out: Path, hand: Hand, round_index: int) -> Path:
    """The small LeRobot dataset of one hand's round of a collection.

    Args:
        out: the collection's output dataset folder.
        hand: the hand.
        round_index: the round, from 0.

    Returns:
        ``<out>.parts/<hand id>/round-NNNN``.
    """
    return parts_dir(out) / hand.id / f"round-{round_index:04d}"


HANDS_PER_BATCH = 12  # hands simulated together: a DAgger student acts for all their envs in one call per step


def rollout_round(tasks: list[CubeRotation], policies: list[ExpertPolicy], seeds: list[tuple[int, ...]],
                  episodes: list[int], action_noise: float = 0.0,
                  actor: HandsPolicy | None = None) -> list[tuple[list[dict], dict]]:
    """Simulate one round of several hands side by side, each from its own seed, as if alone: per hand,
    the first ``episodes[i]`` envs' episodes as schema arrays (frames up to and including the step that
    ended each episode), and the round's yaw and drops.

    The recorded action is always the hand's expert's (``policies[i]``). The hand executes it, or with
    ``action_noise`` it plus N(0, noise²) clipped to [-1, 1] (DART), or with ``actor`` (DAgger: a
    student acting for every hand's envs in one call, see :class:`~lerobot_get.sim.evaluate.HandsPolicy`)
    the actor's action. A hand's round depends only on its own seed, except through the actor's
    arithmetic on the larger batch.

    Args:
        tasks: one ``auto_reset=False`` task per hand, all with the same ``episode_steps``.
        policies: each task's expert, acting for its ``num_envs`` envs.
        seeds: each task's round seed (its randomisation and its DART noise).
        episodes: how many of each task's envs' episodes to return (<= its ``num_envs``).
        action_noise: DART's std on the executed action (0: none).
        actor: DAgger's student, acting instead of the experts (None: the experts act).

    Returns:
        Per task, (episodes, stats): each episode a dict feature key -> (frames, width) float32 schema
        array, and the round's ``yaw`` (rad), ``drops`` and ``env_seconds`` (s simulated, counted until
        each episode ended).

    Raises:
        ActionError: an expert's or the actor's action is not finite (nothing of the round is returned).
    """
    noises = []
    for task, seed in zip(tasks, seeds, strict=True):
        task.rng = np.random.default_rng(seed)
        noises.append(np.random.default_rng((*seed, 1)))
        task.reset()
    if actor is not None:
        for i, task in enumerate(tasks):
            actor.reset(i, np.arange(task.num_envs))
    steps = tasks[0].config.episode_steps
    slots_of = [slot_index(task.hand) for task in tasks]
    views, lengths, alive, yaw, drops = [], [], [], np.zeros(len(tasks)), np.zeros(len(tasks), dtype=int)
    for task, slots in zip(tasks, slots_of, strict=True):
        n = task.num_envs
        view = {k: v.reshape(steps, n, *v.shape[1:]) for k, v in empty_frames(steps * n).items()}  # (step, env, ...)
        view["observation.joint_mask"][:] = to_slots(np.ones(len(slots)), slots)
        view["observation.hand_index"][:] = hand_code(task.hand.id)
        views.append(view)
        lengths.append(np.full(n, steps))
        alive.append(np.ones(n, dtype=bool))
    observations = [task.observation() for task in tasks]
    for t in range(steps):
        labels = [policy(obs) for policy, obs in zip(policies, observations, strict=True)]
        for task, slots, view, label in zip(tasks, slots_of, views, labels, strict=True):
            if not np.isfinite(label).all():  # a label is recorded even where it is not executed (DAgger)
                raise ActionError(f"hand {task.hand.id}'s expert gave a NaN or inf action "
                                  f"({int((~np.isfinite(label)).sum())} of {label.size} values): its checkpoint "
                                  "is broken; nothing of this round is written")
            view["observation.state"][t] = to_slots(task.q, slots)
            view["observation.pd_target"][t] = to_slots(task.target, slots)
            view["observation.phase"][t] = task.phase
            view["action"][t] = to_slots(label, slots)
        if actor is not None:
            actions = actor(observations)
        elif action_noise:
            actions = [np.clip(a + action_noise * noise.standard_normal(a.shape), -1.0, 1.0)
                       for a, noise in zip(labels, noises, strict=True)]
        else:
            actions = labels
        for i, (task, action) in enumerate(zip(tasks, actions, strict=True)):
            try:
                observations[i], _, terminated, _, info = task.step(action)
            except ActionError as e:  # the labels (and DART noise on them, clipped) are finite: the student is not
                raise ActionError(f"hand {task.hand.id}, the student acting: {e}") from None
            yaw[i] += info["yaw_step"][alive[i]].sum()
            drops[i] += info["dropped"][alive[i]].sum()
            ended = alive[i] & terminated
            lengths[i][ended] = t + 1
            alive[i] &= ~ended
        if not any(a.any() for a in alive):  # every episode has ended: the steps left would record nothing
            break
    return [([{k: v[: length[e], e] for k, v in view.items()} for e in range(count)],
             {"yaw": float(yaw[i]), "drops": int(drops[i]), "env_seconds": float(length.sum() / FPS)})
            for i, (view, length, count) in enumerate(zip(views, lengths, episodes, strict=True))]


def write_part(root: Path, repo_id: str, hands: list[Hand], episodes: list[dict]) -> None:
    """One finalised LeRobot dataset of ``episodes`` (schema arrays), recorded on ``hands`` (one per
    episode); its embodiments file, written last, marks it complete. Each episode goes to LeRobot whole
    (``save_episode(episode_data=...)``), the same rows ``add_frame`` per frame would give, without
    validating every frame one by one (the arrays come from :func:`~lerobot_get.datasets.schema.empty_frames`).

    Args:
        root: the part's folder; a half-written one left there is replaced.
        repo_id: the part's LeRobot repo id.
        hands: the hand of each episode.
        episodes: each episode as schema arrays, feature key -> (frames, width), as
            :func:`rollout_round` returns them.
    """
    from lerobot.datasets import LeRobotDataset

    if root.exists():
        shutil.rmtree(root)  # a part left half-written by an interrupted run
    root.parent.mkdir(parents=True, exist_ok=True)
    dataset = LeRobotDataset.create(repo_id=repo_id, fps=FPS, features=FEATURES, root=root, robot_type=ROBOT_TYPE,
                                    use_videos=False)
    try:
        for episode in episodes:
            length = len(episode["action"])
            dataset.save_episode(episode_data={
                **{k: np.asarray(v, dtype=np.float32) for k, v in episode.items()}, "size": length,
                "task": [TASK_DESCRIPTION] * length, "episode_index": dataset.meta.total_episodes,
                "frame_index": np.arange(length), "timestamp": np.arange(length) / FPS,
                "index": None, "task_index": None})  # keys LeRobot's check wants; save_episode fills them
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


def _collect_group(hands: list[Hand], todo: dict[str, list[int]], experts: dict[str, Path], out: Path, repo_id: str,
                   config: CollectConfig, summary: dict, bar: tqdm, progress: bool, actor) -> None:
    """Simulate the missing rounds of ``hands`` side by side, round by round, writing each hand's part as
    its round ends; per-hand yaw, drops and env seconds add up in ``summary["hands"]``."""
    if not hands:
        return
    task_config = TaskConfig(physics=config.physics, episode_steps=config.episode_steps,
                             randomization=Randomization(enabled=True, pushes=False,
                                                         **(PD_GAINS_GET_ZERO if config.pd_gains else {})))
    total = config.episodes()
    tasks = []
    try:
        for hand in hands:
            grasps = load_grasps(hand, config.physics, threads=config.threads, progress=progress)
            tasks.append(CubeRotation(hand, grasps, config.num_envs, task_config, seed=config.seed,
                                      threads=config.threads, auto_reset=False))
        policies = [ExpertPolicy.load(experts[h.id], config.num_envs, h) for h in hands]
        drivers = {}  # the student, loaded once per set of hands driven together (every round, unless resumed)
        for r in sorted({r for h in hands for r in todo[h.id]}):
            members = [i for i, h in enumerate(hands) if r in todo[h.id]]
            if actor is not None and tuple(members) not in drivers:
                drivers[tuple(members)] = actor([tasks[i] for i in members])
            count = min(config.num_envs, total - r * config.num_envs)
            bar.set_postfix(hands=f"{hands[members[0]].id}..{hands[members[-1]].id}", round=r)
            t0 = time.perf_counter()
            results = rollout_round([tasks[i] for i in members], [policies[i] for i in members],
                                    [(config.seed, hand_code(hands[i].id), r) for i in members], [count] * len(members),
                                    config.action_noise, drivers.get(tuple(members)))
            summary["sim_s"] += time.perf_counter() - t0
            for i, (episodes, round_stats) in zip(members, results, strict=True):
                t1 = time.perf_counter()
                write_part(part_dir(out, hands[i], r), repo_id, [hands[i]] * len(episodes), episodes)
                summary["write_s"] += time.perf_counter() - t1
                summary["frames_written"] += sum(len(e["action"]) for e in episodes)
                stats = summary["hands"][hands[i].id]
                for k in ("yaw", "drops", "env_seconds"):
                    stats[k] += round_stats[k]
                bar.update(count)
    finally:
        for task in tasks:
            task.close()


def collect(hands: list[Hand], experts: dict[str, Path], out: str | Path, config: CollectConfig = CollectConfig(),
            repo_id: str | None = None, progress: bool = True, actor=None, actor_id: str | None = None) -> dict:
    """Collect ``config.hours`` of expert demonstrations per hand into the dataset ``out``. Returns a
    summary: frames, episodes, timings (simulation vs writing), bytes per frame, demo deg/s per hand
    (of the hand as it was driven: with ``actor``, the student's score on the round's episodes).

    Args:
        hands: the hands to collect on.
        experts: hand id -> its expert's ``policy.pt``.
        out: the dataset folder to make (must not exist; its ``.parts`` sibling holds finished rounds).
        config: how much and how (:class:`CollectConfig`).
        repo_id: the dataset's repo id (default ``local/<out name>``).
        progress: show a progress bar of episodes.
        actor: DAgger, optional: ``actor(tasks)`` gives the policy that drives the hands of ``tasks`` (up
            to ``HANDS_PER_BATCH`` at a time; a :class:`~lerobot_get.sim.evaluate.HandsPolicy`, e.g.
            ``eval.sim_policy.hands_policy_factory``'s); the expert still labels every frame.
        actor_id: what identifies the actor for resuming (e.g. a hash of its weights).

    Returns:
        ``root``, ``repo_id``, ``episodes``, ``frames``, ``hours``; ``hands``: per hand ``rounds_resumed``
        and, for the rounds simulated now, ``deg_per_s`` and ``drops_per_min``; timings ``sim_s``,
        ``write_s``, ``merge_s`` (s), ``frames_written``, ``frames_per_s_written``, ``data_bytes_per_frame``.

    Raises:
        DemoError: ``out`` exists, or its parts were made with other settings, hands, experts or actor.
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
    total = config.episodes()
    summary = {"hands": {}, "sim_s": 0.0, "write_s": 0.0, "frames_written": 0}
    bar = tqdm(total=total * len(hands), desc="demos", unit="episode", disable=None if progress else True)
    for first in range(0, len(hands), HANDS_PER_BATCH):
        group = hands[first:first + HANDS_PER_BATCH]
        todo = {}
        for hand in group:
            done = [r for r in range(config.rounds()) if (part_dir(out, hand, r) / EMBODIMENTS_FILE).exists()]
            bar.update(min(len(done) * config.num_envs, total))
            todo[hand.id] = [r for r in range(config.rounds()) if r not in done]
            summary["hands"][hand.id] = {"yaw": 0.0, "drops": 0, "env_seconds": 0.0, "rounds_resumed": len(done)}
        _collect_group([h for h in group if todo[h.id]], todo, experts, out, repo_id, config, summary, bar,
                       progress, actor)
    for stats in summary["hands"].values():
        seconds, yaw, drops = stats.pop("env_seconds"), stats.pop("yaw"), stats.pop("drops")
        if seconds:  # demo quality of the rounds simulated now
            stats.update(deg_per_s=round(math.degrees(yaw / seconds), 2),
                         drops_per_min=round(drops / (seconds / 60), 3))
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
