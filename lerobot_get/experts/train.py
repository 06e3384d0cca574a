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
import os
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

import torch
from rsl_rl.runners import OnPolicyRunner
from tqdm import tqdm

from lerobot_get.errors import ExpertError
from lerobot_get.experts.config import ExpertConfig, changed_training
from lerobot_get.experts.policy import ExpertPolicy, export_policy
from lerobot_get.experts.runner import Deadline, HookedRunner, TrainingPaused, pause_on_signals
from lerobot_get.experts.vec_env import RotationVecEnv
from lerobot_get.experts.warm_start import source_hand, warm_start_actor
from lerobot_get.files import write_atomic
from lerobot_get.hands.spec import Hand
from lerobot_get.machine import cpu_flags, cpu_model
from lerobot_get.sim.evaluate import evaluate
from lerobot_get.sim.grasps import load_grasps
from lerobot_get.sim.step_rate import machine_step_rate
from lerobot_get.sim.task import CubeRotation

PASS_DEG_PER_S = 12.0  # GET-Zero's bar: a full turn within 30 s on average
# Ours on top: the cube held for those 30 s. The metric counts a falling cube's yaw, so a policy that
# flings the cube passes GET-Zero's bar alone (docs/experts.md, "The bar").
MAX_DROPS_PER_MIN = 2.0
BAR = f">= {PASS_DEG_PER_S:g} deg/s, <= {MAX_DROPS_PER_MIN:g} drops/min"  # how messages name it


def meets_bar(score: dict) -> bool:
    """GET-Zero's bar (>= 12 deg/s), with at most one drop per 30 s.

    Args:
        score: an evaluation's result (``deg_per_s``, ``drops_per_min``).

    Returns:
        True when it meets both.
    """
    return score["deg_per_s"] >= PASS_DEG_PER_S and score["drops_per_min"] <= MAX_DROPS_PER_MIN


def _commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _write_json(path: Path, data: dict) -> None:
    write_atomic(path, json.dumps(data, indent=1) + "\n")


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
                self.runner = HookedRunner(self.env, cfg, log_dir=str(self.out / "tb"), device="cpu")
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
                with contextlib.redirect_stdout(self.log), pause_on_signals() as self.stop_requests:
                    self.runner.learn(iterations - self.state["iteration"])
        except Deadline:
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
            raise Deadline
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
