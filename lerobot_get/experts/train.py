"""One resumable PPO training of a per-hand expert with rsl-rl's ``OnPolicyRunner``.

:class:`ExpertTraining` holds one run (load / learn / save / finish, as the runner splits them);
:func:`train_expert` runs it. The runner's ``learn()`` runs once; its per-iteration save hook
(``ExpertTraining.on_iteration``) is where we show progress (training
yaw rate), evaluate the deterministic policy on a quick version of the metric (the learning curve),
and checkpoint every few minutes, so a crash loses at most one checkpoint interval (SIGINT/SIGTERM:
one iteration, see :class:`TrainingPaused`). rsl-rl's own console report goes to ``train.log``; its
tensorboard scalars, and ours, to ``tb/``.
"""

from __future__ import annotations

import contextlib
import copy
import json
import math
import os
import pickle
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import torch
from rsl_rl.runners import OnPolicyRunner
from tqdm import tqdm

from lerobot_get.errors import ExpertError
from lerobot_get.experts.policy import ExpertPolicy, export_policy
from lerobot_get.experts.vec_env import RotationVecEnv
from lerobot_get.experts.warm_start import source_hand, warm_start_actor
from lerobot_get.files import write_atomic
from lerobot_get.hands.spec import Hand
from lerobot_get.machine import cpu_flags, cpu_model, native_bf16
from lerobot_get.sim.evaluate import evaluate
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.step_rate import machine_step_rate
from lerobot_get.sim.task import TRAINING_CUBES_PER_SCALE, CubeRotation, Randomization, RewardWeights, TaskConfig

PASS_DEG_PER_S = 12.0  # GET-Zero's bar: a full turn within 30 s on average
# Ours on top: the cube held for those 30 s. The metric counts a falling cube's yaw, so a policy that
# flings the cube passes GET-Zero's bar alone (docs/experts.md, "The bar").
MAX_DROPS_PER_MIN = 2.0
BAR = f">= {PASS_DEG_PER_S:g} deg/s, <= {MAX_DROPS_PER_MIN:g} drops/min"  # how messages name it
# The rules of a training's flags, as messages state them (ExpertConfig checks --envs and --threads,
# the CLI the run's own --seed, --iterations and --minutes).
COUNTS_RULE = "--envs and --iterations must be >= 1 and --minutes > 0"
SEED_RULE = "--seed must be >= 0 and --threads >= 1"


def meets_bar(score: dict) -> bool:
    """GET-Zero's bar (>= 12 deg/s), with at most one drop per 30 s.

    Args:
        score: an evaluation's result (``deg_per_s``, ``drops_per_min``).

    Returns:
        True when it meets both.
    """
    return score["deg_per_s"] >= PASS_DEG_PER_S and score["drops_per_min"] <= MAX_DROPS_PER_MIN


def expert_task() -> TaskConfig:
    """The task experts train on: GET-Zero's, but with the rewarded yaw rate clipped at 0.5 rad/s, not 0.25,
    and each episode's cube drawn from a pool made when the task starts (the scores stay GET-Zero's protocol).

    A finger gait turns the cube in bursts, so its per-step yaw rate often passes 0.25 rad/s (14.3
    deg/s) even when it averages 7: with GET-Zero's clip a faster gait earns little more while its pose
    penalty grows (docs/experts.md, "The recipe"). The pool lets envs holding the same cube share one
    model, which keeps the models in cache (docs/simulator.md, "Cubes share models").

    Returns:
        A fresh :class:`TaskConfig` (``yaw_rate_clip`` 0.5 rad/s, ``TRAINING_CUBES_PER_SCALE`` cubes per scale).
    """
    return TaskConfig(reward=RewardWeights(yaw_rate_clip=0.5),
                      randomization=Randomization(cubes_per_scale=TRAINING_CUBES_PER_SCALE))


# What shapes the learning, beyond the task, the batch and the networks (which a run's identity names on
# their own). The rest (threads, bf16, evaluation and checkpoint cadence) may change when a run resumes.
TRAINING_SETTINGS = ("init_std", "learning_rate", "desired_kl", "epochs", "mini_batches", "gamma", "lam",
                     "entropy_coef", "pushes")


@dataclass
class ExpertConfig:
    """One expert training's settings; ``__post_init__`` refuses bad values in one ValueError.

    Args:
        num_envs: envs simulated together (``--envs``).
        steps_per_env: control steps each env adds per PPO iteration.
        actor_hidden, critic_hidden: MLP hidden layer sizes.
        init_std: the Gaussian action std at the start (actions in [-1, 1] units).
        learning_rate: PPO's initial learning rate (adapted to ``desired_kl``).
        desired_kl: the KL divergence per update the adaptive schedule aims at.
        epochs, mini_batches: passes over each iteration's batch, and mini-batches per pass.
        gamma, lam: discount and GAE lambda, per control step.
        entropy_coef: PPO's entropy bonus.
        mixed_precision: the PPO update under bf16 autocast (default: where the CPU multiplies bf16 natively).
        pushes: random pushes on the cube while training.
        threads: torch and MuJoCo threads (``--threads``).
        checkpoint_minutes: training wall time between checkpoints, min.
        eval_minutes: training wall time between quick evaluations (the learning curve), min.
        eval_envs, eval_steps: a quick evaluation's envs and control steps.
        final_eval_envs, final_eval_steps: the manifest's score, the paper's protocol (100 x 500).
        task: the task trained on (:func:`expert_task`).
    """

    num_envs: int = 512
    steps_per_env: int = 24
    # [512, 256, 128] (the prototype's) made the PPO update 4x slower on 2 cores for no gain seen.
    actor_hidden: tuple[int, ...] = (256, 128)
    critic_hidden: tuple[int, ...] = (256, 128)
    init_std: float = 0.5
    learning_rate: float = 1e-3
    desired_kl: float = 0.01
    epochs: int = 5
    mini_batches: int = 4
    gamma: float = 0.99
    lam: float = 0.95
    entropy_coef: float = 0.0
    # rsl-rl's bf16 autocast of the PPO update, on where the CPU multiplies bf16 in hardware: the update is a
    # third of a training job's time and runs faster in bf16, and the recipe still meets the bar with it
    # (docs/experts.md, "The bf16 PPO update")
    mixed_precision: bool = field(default_factory=native_bf16)
    pushes: bool = True
    threads: int = 2
    checkpoint_minutes: float = 3.0
    eval_minutes: float = 1.5
    eval_envs: int = 64  # quick evaluations for the learning curve and --stop-at
    # one whole 20 s episode: gaits slow down late in an episode, so the first 10 s read up to 2.6 deg/s
    # above the final score (008: 13.55 in 10 s, 10.95 in 25 s) and stopped runs below the bar
    eval_steps: int = 400
    final_eval_envs: int = 100  # the paper's protocol, for the manifest's score
    final_eval_steps: int = 500
    task: TaskConfig = field(default_factory=expert_task)

    def __post_init__(self):
        """One-line ValueErrors; the fields the CLI sets (--envs, --threads) are named by their flags."""
        if self.num_envs < 1:
            raise ValueError(f"{COUNTS_RULE}, got envs {self.num_envs}")
        if self.threads < 1:
            raise ValueError(f"{SEED_RULE}, got threads {self.threads}")
        v = vars(self)
        bad = [f"{name} must be >= {low}, got {v[name]}" for name, low in (
            ("steps_per_env", 1), ("epochs", 1), ("mini_batches", 1), ("eval_envs", 1), ("final_eval_envs", 1),
            ("eval_steps", 4), ("final_eval_steps", 4),  # the metric needs more than 3 steps
            ("entropy_coef", 0), ("checkpoint_minutes", 0), ("eval_minutes", 0)) if not v[name] >= low]
        bad += [f"{name} must be > 0, got {v[name]}" for name in ("init_std", "learning_rate", "desired_kl")
                if not v[name] > 0]
        bad += [f"{name} must be in [0, 1], got {v[name]}" for name in ("gamma", "lam")
                if not 0 <= v[name] <= 1]
        bad += [f"{name} must be a non-empty list of layer sizes >= 1, got {v[name]!r}"
                for name in ("actor_hidden", "critic_hidden") if not v[name] or min(v[name]) < 1]
        if bad:
            raise ValueError(f"ExpertConfig: {'; '.join(bad)}")

    def rsl_rl(self) -> dict:
        """The ``OnPolicyRunner`` config of these settings.

        Returns:
            rsl-rl's runner dict (PPO with an adaptive schedule, MLP actor and critic with observation
            normalisation, a Gaussian action distribution), a fresh copy: the runner mutates what it is given.
        """
        return copy.deepcopy({
            "num_steps_per_env": self.steps_per_env,
            "save_interval": 10**9,  # checkpoints are ours (atomic, by wall time)
            "obs_groups": {"actor": ["policy"], "critic": ["policy", "critic"]},
            "check_for_nan": True,
            "algorithm": {"class_name": "PPO", "learning_rate": self.learning_rate, "schedule": "adaptive",
                          "desired_kl": self.desired_kl, "num_learning_epochs": self.epochs,
                          "num_mini_batches": self.mini_batches, "gamma": self.gamma, "lam": self.lam,
                          "entropy_coef": self.entropy_coef, "use_mixed_precision": self.mixed_precision,
                          "clip_param": 0.2, "value_loss_coef": 1.0,
                          "max_grad_norm": 1.0},
            "actor": {"class_name": "MLPModel", "hidden_dims": list(self.actor_hidden), "activation": "elu",
                      "obs_normalization": True,
                      "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": self.init_std}},
            "critic": {"class_name": "MLPModel", "hidden_dims": list(self.critic_hidden), "activation": "elu",
                       "obs_normalization": True},
        })


def changed_training(settings: dict) -> dict:
    """The learning settings that differ from the defaults: part of a run's identity, so that a run is
    resumed under the settings it began with, and shown in its curve's label.

    Args:
        settings: an ``ExpertConfig``'s fields (``vars(config)``) or a manifest's ``config``.

    Returns:
        ``{name: value}`` of the ``TRAINING_SETTINGS`` in ``settings`` that differ from ``ExpertConfig``'s
        defaults (empty on the defaults).
    """
    defaults = {f.name: f.default for f in fields(ExpertConfig)}
    return {name: settings[name] for name in TRAINING_SETTINGS if name in settings and settings[name] != defaults[name]}


def scaled_reward(config: ExpertConfig, scales: dict[str, float]) -> ExpertConfig:
    """``config`` with some terms of its task's reward multiplied (``expert train --reward-scale``).

    A run fast enough for the bar that drops the cube too often goes on whole from its own
    ``policy.pt`` with ``{"drop": 3}`` (docs/experts.md, "A run that drops the cube"). The reward is
    part of a run's identity, so a run resumes only under the scales it began with.

    Args:
        config: the training's settings (left unchanged).
        scales: ``{term: factor}``; a term is a field of :class:`RewardWeights` (a weight, or one of the
            bounds ``yaw_rate_clip`` in rad/s and ``cube_linvel_cap`` in m/s on |v|_1), a factor a
            finite number > 0.

    Returns:
        A copy of ``config`` whose ``task.reward`` has each named term multiplied by its factor.

    Raises:
        ExpertError: a term that is not a reward field, or a factor that is not finite and > 0 (one line).
    """
    weights = config.task.reward
    terms = sorted(f.name for f in fields(weights))
    for term, factor in scales.items():
        if term not in terms or not 0 < factor < math.inf:
            raise ExpertError(f"--reward-scale {term}={factor:g}: want TERM=FACTOR with TERM one of "
                              f"{', '.join(terms)} and FACTOR a finite number > 0")
    reward = replace(weights, **{term: getattr(weights, term) * factor for term, factor in scales.items()})
    return replace(config, task=replace(config.task, reward=reward))


def _commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _write_json(path: Path, data: dict) -> None:
    write_atomic(path, json.dumps(data, indent=1) + "\n")


class _Deadline(Exception):
    """Raised from the iteration hook to end ``learn()`` when the wall-time budget is spent."""


class TrainingPaused(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a training at the end of an iteration, after checkpointing it.

    A ``KeyboardInterrupt``, so it passes the farm's per-seed ``except Exception`` and stops the farm.
    """


@contextlib.contextmanager
def _stop_requests():
    """Within: SIGINT/SIGTERM only append to the yielded list (the hook checkpoints and stops at the end
    of the iteration, so a pause loses one iteration, not a checkpoint interval); a second signal
    acts as usual at once. Signals the process ignores (SIGINT in a background job) stay ignored."""
    requested: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield requested
        return
    previous = {}

    def request(signum, frame):
        requested.append(signum)
        signal.signal(signum, previous[signum])

    for signum in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(signum) is not signal.SIG_IGN:
            previous[signum] = signal.signal(signum, request)
    try:
        yield requested
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def load_checkpoint(path: Path) -> dict:
    """A ``checkpoint.pt`` read with ``torch.load(weights_only=True)``: tensors, numbers, strings and plain
    containers only. rsl-rl's own ``runner.load`` unpickles with ``weights_only=False``, where a crafted
    file runs code; this reader refuses anything but data, in one line, before any of it is used.

    Args:
        path: the run's ``checkpoint.pt`` (rsl-rl's save: state dicts, ``iter``, ``infos``).

    Returns:
        The checkpoint's dict: ``actor_state_dict``, ``critic_state_dict``, ``optimizer_state_dict``,
        ``iter``, ``infos`` (our run state: identity, counters, curve, random states).

    Raises:
        ExpertError: the file asks to build a Python object, cannot be read, or holds no rsl-rl state dicts.
    """
    try:
        loaded = torch.load(path, weights_only=True, map_location="cpu")
    except pickle.UnpicklingError as e:  # weights_only's refusal: the file names a Python object to build
        named = re.search(r"GLOBAL (\S+)", str(e))
        what = f"the Python object {named.group(1)}" if named else "a Python object"
        raise ExpertError(f"{path} is not a plain checkpoint: it asks to build {what} (only tensors, numbers and "
                          "plain containers are read); refused, nothing was loaded") from None
    except (RuntimeError, OSError, EOFError, ValueError) as e:
        raise ExpertError(f"{path} cannot be read (truncated, or not an expert checkpoint): "
                          f"{(str(e).splitlines() or [type(e).__name__])[0] or type(e).__name__}") from None
    if not isinstance(loaded, dict) or not {"actor_state_dict", "critic_state_dict", "optimizer_state_dict",
                                            "iter", "infos"} <= set(loaded):
        raise ExpertError(f"{path} is not an expert checkpoint (no rsl-rl state dicts in it)")
    return loaded


class _HookedRunner(OnPolicyRunner):
    """rsl-rl's runner, its periodic ``save()`` (every iteration here) calling our between-iteration work
    (``ExpertTraining.on_iteration``); ``write_checkpoint`` is rsl-rl's own save."""

    hook = None

    def save(self, path: str, infos: dict | None = None) -> None:  # learn()'s periodic and final save
        self.hook()

    def write_checkpoint(self, path: str, infos: dict) -> None:
        super().save(path, infos)

    def load_safely(self, path: Path, load_cfg: dict | None = None) -> dict:
        """rsl-rl's ``load`` fed a checkpoint read by :func:`load_checkpoint` (never unpickled by rsl-rl)."""
        loaded = load_checkpoint(path)
        try:
            if self.alg.load(loaded, load_cfg, strict=True):
                self.current_learning_iteration = loaded["iter"]
        except (RuntimeError, ValueError, KeyError) as e:  # another network's shapes, a partial state dict
            raise ExpertError(f"{path} does not fit this run's networks: {str(e).splitlines()[0]}") from None
        return loaded["infos"]


class ExpertTraining:
    """One expert's PPO training in a run folder, split as rsl-rl's ``OnPolicyRunner`` is.

    ``load()`` resumes from ``checkpoint.pt``; ``learn(iterations, minutes)`` trains, calling
    ``on_iteration()`` between iterations (progress, ``quick_eval()`` for the learning curve, ``save()``
    every few minutes, the wall-time deadline, SIGINT/SIGTERM); ``finish()`` checkpoints, exports
    ``policy.pt``, scores it with the paper's protocol and writes ``manifest.json``; ``close()`` frees
    the simulator and the log. :func:`train_expert` runs the whole sequence.

    Args:
        hand: the hand to train.
        out: the run folder (created).
        seed: torch's and the task's seed.
        resume: continue the run in ``out`` (its ``checkpoint.pt`` must exist).
        config: the settings (default ``ExpertConfig()``).
        progress: show a progress bar and the quick evaluations.
        warm_start: a ``policy.pt`` to begin from (:meth:`start_from`), recorded in the run's identity.

    Raises:
        FileExistsError: ``out`` already holds a run and ``resume`` is False.
        FileNotFoundError: ``resume`` and no ``checkpoint.pt`` in ``out``.
    """

    def __init__(self, hand: Hand, out: str | Path, seed: int = 0, resume: bool = False,
                 config: ExpertConfig | None = None, progress: bool = True, warm_start: Path | None = None):
        self.config = config = config or ExpertConfig()
        self.hand, self.out, self.seed, self.progress = hand, Path(out), seed, progress
        self.checkpoint = self.out / "checkpoint.pt"
        if not resume and (self.checkpoint.exists() or (self.out / "manifest.json").exists()):
            raise FileExistsError(f"{self.out} already holds a training run; "
                                  "pass --resume to continue it or choose another --out")
        if resume and not self.checkpoint.exists():
            raise FileNotFoundError(f"{self.out} has no checkpoint.pt to resume from")
        self.out.mkdir(parents=True, exist_ok=True)
        torch.manual_seed(seed)
        torch.set_num_threads(config.threads)

        self.task_config = copy.deepcopy(config.task)
        self.task_config.randomization.pushes = config.pushes
        grasps = load_grasps(hand, self.task_config.physics, threads=config.threads, progress=progress)
        self.task = CubeRotation(hand, grasps, config.num_envs, self.task_config, seed=seed, threads=config.threads)
        self.log = None
        self._closed = False
        try:
            self.env = RotationVecEnv(self.task)
            cfg = config.rsl_rl()
            cfg["save_interval"] = 1  # on_iteration runs after every iteration and decides what to do
            self.log = open(self.out / "train.log", "a")
            with contextlib.redirect_stdout(self.log):  # rsl-rl prints the networks and a report per iteration
                self.runner = _HookedRunner(self.env, cfg, log_dir=str(self.out / "tb"), device="cpu")
        except BaseException:
            self.close()
            raise
        self.runner.hook = self.on_iteration
        # a warm start is part of the run: resuming with another (or none) would mix two runs
        self.warm_source = None if warm_start is None else source_hand(Path(warm_start))
        self.warm_start = None if warm_start is None else {"hand": self.warm_source.id, "policy": str(warm_start)}
        self.identity = {"hand": hand.id, "seed": seed, "num_envs": config.num_envs,
                         "steps_per_env": config.steps_per_env, "actor_hidden": list(config.actor_hidden),
                         "critic_hidden": list(config.critic_hidden), "reward": asdict(self.task_config.reward),
                         "warm_start": self.warm_start and self.warm_start["hand"],
                         # episodes start from grasps around this pose: another pose is another task
                         "grasp_pose": [round(float(a), 4) for a in hand.grasp_pose]}
        if training := changed_training(vars(config)):  # only then: runs on the defaults keep their identity
            self.identity["training"] = training
        self.state = {"identity": self.identity, "iteration": 0, "env_steps": 0, "wall_s": 0.0,
                      "time_to_pass_s": None, "steps_to_pass": None, "curve": []}
        self.steps_per_iteration = config.num_envs * config.steps_per_env
        self.iterations, self.minutes, self.stop_at, self.first_new_point = 0, None, None, 0  # learn()'s budget
        self.warm_point = 0  # 1 once start_from() has scored the warm start
        self.stop_requests: list[int] = []
        self.bar = None
        self._start_clocks()

    def start_from(self, policy: Path) -> None:
        """Begin from a shipped expert's actor (see :mod:`lerobot_get.experts.warm_start`), and score it as
        it is: the curve's first point, at 0 steps, is how well the source's gait transfers unchanged.

        A ``policy.pt`` of this same hand with its run's ``checkpoint.pt`` beside it is continued whole:
        actor, action std, critic and optimiser (rsl-rl's own partial load), so a run can go on under other
        settings (a heavier drop penalty) without the fresh critic and std of a warm start, which undo the gait
        the run has learned (docs/experts.md, "Warm starts" and "A run that drops the cube").

        Args:
            policy: the source ``policy.pt`` (the one given to the constructor as ``warm_start``).

        Raises:
            ExpertError: the source cannot be loaded, mapped, or (same hand) continued.
        """
        checkpoint = Path(policy).with_name("checkpoint.pt")
        if self.warm_source.id == self.hand.id and checkpoint.exists():
            try:
                self.runner.load_safely(checkpoint, load_cfg={"actor": True, "critic": True, "optimizer": True})
            except ExpertError as e:
                raise ExpertError(f"warm start cannot be continued: {e}") from None
        else:
            warm_start_actor(self.runner.alg.get_policy(), Path(policy), self.warm_source, self.hand,
                             self.task_config.history)
        self.quick_eval()
        self.warm_point = 1

    def _start_clocks(self) -> None:
        self.started = time.monotonic() - self.state["wall_s"]
        self.clock = {"eval": time.monotonic(), "checkpoint": time.monotonic()}

    def load(self) -> None:
        """Continue the run in ``checkpoint.pt``: weights, optimiser, counters, curve and random states."""
        saved = self.runner.load_safely(self.checkpoint)
        saved = saved if isinstance(saved, dict) else {}
        if saved.get("identity") != self.identity:
            raise ExpertError(f"{self.out} holds a run of {saved.get('identity')}, not of {self.identity}: "
                              "resume it with the same hand, seed and settings, or choose another --out")
        self.state = saved["state"] | {"identity": self.identity}
        torch.set_rng_state(saved["torch_rng"])
        self.task.rng.bit_generator.state = saved["task_rng"]
        self.runner.current_learning_iteration = self.state["iteration"]

    def learn(self, iterations: int, minutes: float | None = None, stop_at: float | None = None) -> None:
        """Train until ``iterations`` in all (resumed ones count), ``minutes`` of training wall time, or
        (with ``stop_at``) the first quick evaluation at >= ``stop_at`` deg/s and <= 2 drops/min.

        Args:
            iterations: PPO iterations in all, each ``num_envs`` x ``steps_per_env`` env steps.
            minutes: training wall time in all, min (None: no limit).
            stop_at: deg/s to stop at (None: never early).

        Raises:
            TrainingPaused: SIGINT or SIGTERM, after the iteration's checkpoint.
        """
        self.iterations, self.minutes, self.stop_at = iterations, minutes, stop_at
        # only this call's evaluations can stop it (a resumed run that stopped before goes on), and the
        # evaluation at 0 steps of a warm start made just before
        self.first_new_point = len(self.state["curve"]) - self.warm_point
        self._start_clocks()
        self.bar = tqdm(total=iterations, initial=self.state["iteration"], unit="it",
                        desc=f"expert {self.hand.id} seed {self.seed}", disable=None if self.progress else True)
        try:
            if self.state["iteration"] < iterations and not self._out_of_time() and not self.reached_stop():
                with contextlib.redirect_stdout(self.log), _stop_requests() as self.stop_requests:
                    self.runner.learn(iterations - self.state["iteration"])
        except _Deadline:
            pass
        finally:
            self.bar.close()
            if self.runner.logger.writer is not None:
                self.runner.logger.writer.close()

    def reached_stop(self) -> bool:
        """Whether this ``learn`` call's last quick evaluation met its ``stop_at`` (a warm start's first may).

        Returns:
            True when ``stop_at`` is set and that evaluation has >= ``stop_at`` deg/s and <= 2 drops/min.
        """
        curve = self.state["curve"][self.first_new_point:]
        return (self.stop_at is not None and bool(curve) and curve[-1]["deg_per_s"] >= self.stop_at
                and curve[-1]["drops_per_min"] <= MAX_DROPS_PER_MIN)

    def _out_of_time(self) -> bool:
        return self.minutes is not None and self.state["wall_s"] >= self.minutes * 60

    def quick_eval(self) -> None:
        """The deterministic policy on a quick version of the metric: one point of the learning curve."""
        config, state = self.config, self.state
        policy = self.runner.get_inference_policy()  # as_jit() below copies the normaliser: eval cannot move it
        result = evaluate(self.hand, lambda e: ExpertPolicy.from_module(policy, e.num_envs), envs=config.eval_envs,
                          steps=config.eval_steps, seed=12321, physics=self.task_config.physics,
                          threads=config.threads, progress=False)
        self.runner.alg.train_mode()
        state["wall_s"] = time.monotonic() - self.started
        point = {"wall_s": round(state["wall_s"], 1), "env_steps": state["env_steps"],
                 "deg_per_s": result["deg_per_s"], "drops_per_min": result["drops_per_min"]}
        state["curve"].append(point)
        _log_curve(self.runner, point)
        if state["time_to_pass_s"] is None and result["deg_per_s"] >= PASS_DEG_PER_S:
            state["time_to_pass_s"], state["steps_to_pass"] = point["wall_s"], point["env_steps"]
        if self.progress:
            tqdm.write(f"expert {self.hand.id} seed {self.seed}: {point['deg_per_s']:.1f} deg/s at "
                       f"{point['wall_s'] / 60:.1f} min, {state['env_steps'] / 1e6:.2f}M steps", file=sys.stderr)
        self.clock["eval"] = time.monotonic()

    def save(self) -> None:
        """Checkpoint atomically (``progress.json`` mirrors the counters and curve for ``expert plot``)."""
        tmp = self.out / ".checkpoint.pt.tmp"
        self.runner.write_checkpoint(str(tmp), {"identity": self.identity, "state": self.state,
                                                "torch_rng": torch.get_rng_state(),
                                                "task_rng": self.task.rng.bit_generator.state})
        os.replace(tmp, self.checkpoint)
        _write_json(self.out / "progress.json", self.state)
        self.clock["checkpoint"] = time.monotonic()

    def on_iteration(self) -> None:
        """Between iterations (rsl-rl's periodic save): progress, quick eval, checkpoint, deadline, pause."""
        config, state = self.config, self.state
        done = self.runner.current_learning_iteration + 1
        if done == state["iteration"]:  # learn()'s final save repeats the last iteration's
            return
        state["iteration"], state["env_steps"] = done, done * self.steps_per_iteration
        state["wall_s"] = time.monotonic() - self.started
        self.bar.update(done - self.bar.n)
        self.bar.set_postfix(train_deg_s=f"{self.env.take_yaw_rate():.1f}", divergences=self.task.divergences)
        out_of_time = self._out_of_time()
        if time.monotonic() - self.clock["eval"] >= config.eval_minutes * 60 or done >= self.iterations or out_of_time:
            self.quick_eval()
        stop = out_of_time or self.reached_stop()
        if time.monotonic() - self.clock["checkpoint"] >= config.checkpoint_minutes * 60 or stop:
            self.save()
        if stop:
            raise _Deadline
        if self.stop_requests:
            self.save()
            raise TrainingPaused(f"expert {self.hand.id} seed {self.seed} paused after iteration {done} "
                                 f"(checkpoint {self.checkpoint}): `expert train --resume` "
                                 "or the same farm command continues it")

    def finish(self) -> dict:
        """Checkpoint, export ``policy.pt``, score it (the paper's protocol, with the task's physics and with
        strict physics), close, write ``manifest.json``.

        Returns:
            The manifest: ``hand``, ``seed``, ``iterations``, ``env_steps``, ``wall_time_s``, the quick
            evaluations' ``time_to_12_deg_s`` (s) and ``steps_to_12_deg_s``, ``score`` and ``strict_score``
            (deg/s, drops/min), ``passes``, ``warm_start``, ``stopped_at_bar``, the machine, ``obs_dim``,
            ``dof``, ``joint_names``, the ``config`` and the ``curve``.
        """
        config, state, hand = self.config, self.state, self.hand
        self.save()
        export_policy(self.runner, self.out / "policy.pt")
        final, strict = (score_expert(hand, self.out / "policy.pt", physics, config)
                         for physics in (self.task_config.physics, "strict"))  # strict: does the gait survive it?
        self.close()
        manifest = {
            "hand": hand.id, "seed": self.seed, "iterations": state["iteration"], "env_steps": state["env_steps"],
            "wall_time_s": round(state["wall_s"], 1),
            # from the quick evaluations (eval_envs x eval_steps: 64 envs, one 400-step episode) that make the curve
            "time_to_12_deg_s": state["time_to_pass_s"], "steps_to_12_deg_s": state["steps_to_pass"],
            "commit": _commit(), "warm_start": self.warm_start, "stopped_at_bar": self.reached_stop(),
            "score": final, "strict_score": strict, "passes": meets_bar(final),
            "machine": {"cpu": cpu_model(), "flags": cpu_flags(), "raw_mj_steps_per_s": machine_step_rate()},
            "divergences": self.task.divergences, "obs_dim": self.task.observation().shape[1], "dof": hand.dof,
            "joint_names": hand.joint_names, "config": asdict(config), "curve": state["curve"],
        }
        _write_json(self.out / "manifest.json", manifest)
        return manifest

    def close(self) -> None:
        """Free the simulator's threads and close ``train.log`` (again: nothing)."""
        if self._closed:
            return
        self._closed = True
        self.task.close()
        if self.log is not None:
            self.log.close()


def score_expert(hand: Hand, policy: Path, physics: str, config: ExpertConfig | None = None,
                 progress: bool = True) -> dict:
    """An expert's ``policy.pt`` on the paper's protocol (``config``'s final_eval envs x steps, seed 0).

    Args:
        hand: the hand it drives.
        policy: its ``policy.pt``.
        physics: ``"fast"`` (as trained) or ``"strict"``.
        config: whose ``final_eval_envs``, ``final_eval_steps`` and ``threads`` to use (default the defaults).
        progress: show the evaluation's progress bar.

    Returns:
        The metric's result (:func:`~lerobot_get.sim.evaluate.evaluate`): ``deg_per_s``, ``drops_per_min``, ...
    """
    config = config or ExpertConfig()
    return evaluate(hand, lambda e: ExpertPolicy.load(policy, e.num_envs, hand), envs=config.final_eval_envs,
                    steps=config.final_eval_steps, seed=0, physics=physics, threads=config.threads, progress=progress)


def train_expert(hand: Hand, out: str | Path, seed: int = 0, iterations: int = 700, minutes: float | None = None,
                 resume: bool = False, config: ExpertConfig | None = None, progress: bool = True,
                 warm_start: Path | None = None, stop_at: float | None = None) -> dict:
    """Train (or resume) an expert for ``hand`` in ``out``; returns the manifest written next to ``policy.pt``.

    ``warm_start``: a shipped expert's ``policy.pt`` whose actor the run begins from (weights mapped by
    motor id; one of this hand's own runs goes on whole, see ``ExpertTraining.start_from``; a resumed run
    must name the same one, its checkpoint holds the weights). ``stop_at``: end
    at the first quick evaluation with >= that many deg/s and <= 2 drops/min (the farm's time to the bar).

    ``checkpoint.pt`` holds weights, optimiser, the run's counters and curve, and the random states, in
    one atomically replaced file (``progress.json`` mirrors the counters for ``expert plot``).

    Args:
        hand: the hand to train.
        out: the run folder.
        seed: torch's and the task's seed.
        iterations: PPO iterations in all (resumed ones count).
        minutes: training wall time in all, min (None: no limit).
        resume: continue the run in ``out`` from its checkpoint.
        config: the settings (default ``ExpertConfig()``).
        progress: show progress.
        warm_start: see above.
        stop_at: see above, deg/s.

    Returns:
        The manifest (:meth:`ExpertTraining.finish`).

    Raises:
        FileExistsError: ``out`` already holds a run and ``resume`` is False.
        FileNotFoundError: ``resume`` and no ``checkpoint.pt`` in ``out``.
        ExpertError: ``out`` holds a run of other settings, or a checkpoint or warm start cannot be used.
    """
    training = ExpertTraining(hand, out, seed=seed, resume=resume, config=config, progress=progress,
                              warm_start=warm_start)
    try:
        if resume:
            training.load()
        elif warm_start is not None:
            training.start_from(warm_start)
        training.learn(iterations, minutes, stop_at)
        return training.finish()
    finally:
        training.close()


def _log_curve(runner: OnPolicyRunner, point: dict) -> None:
    writer = runner.logger.writer  # rsl-rl's tensorboard writer: one event file per run
    if writer is not None:
        writer.add_scalar("Eval/deg_per_s", point["deg_per_s"], point["env_steps"])
        writer.add_scalar("Eval/deg_per_s_vs_wall_s", point["deg_per_s"], int(point["wall_s"]))
        writer.add_scalar("Eval/drops_per_min", point["drops_per_min"], point["env_steps"])
