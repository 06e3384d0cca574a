"""An expert training's settings (:class:`ExpertConfig`, checked in ``__post_init__``), the task experts
train on, and the reward scaling of ``expert train --reward-scale``."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, fields, replace

from lerobot_get.errors import ExpertError
from lerobot_get.machine import native_bf16
from lerobot_get.sim.task import TRAINING_CUBES_PER_SCALE, Randomization, RewardWeights, TaskConfig

# The rules of a training's flags, as messages state them (ExpertConfig checks --envs and --threads,
# the CLI the run's own --seed, --iterations and --minutes).
COUNTS_RULE = "--envs and --iterations must be >= 1 and --minutes > 0"
SEED_RULE = "--seed must be >= 0 and --threads >= 1"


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
