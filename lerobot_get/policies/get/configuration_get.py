"""``GETConfig`` (``--policy.type=get``): GET-Zero's Graph Embodiment Transformer and its ablations."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from lerobot.configs import NormalizationMode, PreTrainedConfig
from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.optim import AdamConfig
from lerobot.optim.schedulers import LRSchedulerConfig
from torch.optim import Optimizer
from torch.optim.lr_scheduler import LambdaLR

from lerobot_get.conventions import ACTION, ACTION_SHAPE, OBSERVATION_FEATURES
from lerobot_get.machine import native_bf16

# Paper sizes (GET-Zero Tab. 4) and a CPU preset (d 128, 4 layers: the FK prototype's size).
PRESETS = {"paper": {"dim_model": 512, "n_layers": 8, "n_heads": 16, "dim_feedforward": 1024},
           "small": {"dim_model": 128, "n_layers": 4, "n_heads": 4, "dim_feedforward": 256}}

# The paper's rows: SE = spatial (SPD) bias, PE = parent/child bias, SL = self-model loss, DFS = positional encoding.
ABLATIONS = {
    "ET": {"spatial_bias": False, "parent_child_bias": False, "self_model": False, "dfs_encoding": False},
    "ET+DFS": {"spatial_bias": False, "parent_child_bias": False, "self_model": False, "dfs_encoding": True},
    "ET+SL": {"spatial_bias": False, "parent_child_bias": False, "self_model": True, "dfs_encoding": False},
    "ET+PE+SE": {"spatial_bias": True, "parent_child_bias": True, "self_model": False, "dfs_encoding": False},
    "ET+PE+SL": {"spatial_bias": False, "parent_child_bias": True, "self_model": True, "dfs_encoding": False},
    "ET+SE+SL": {"spatial_bias": True, "parent_child_bias": False, "self_model": True, "dfs_encoding": False},
    "GET": {"spatial_bias": True, "parent_child_bias": True, "self_model": True, "dfs_encoding": False},
}

STATE_KEYS = tuple(OBSERVATION_FEATURES)


@LRSchedulerConfig.register_subclass("inverse_sqrt_with_warmup")
@dataclass
class InverseSqrtWithWarmupSchedulerConfig(LRSchedulerConfig):
    """Linear warm-up over ``warmup_fraction`` of training, then lr ∝ 1/sqrt(step) (GET-Zero)."""

    warmup_fraction: float = 0.15
    num_warmup_steps: int | None = None  # overrides warmup_fraction when set

    def build(self, optimizer: Optimizer, num_training_steps: int) -> LambdaLR:
        """Args: the optimiser and the run's total optimiser steps. Returns: the ``LambdaLR`` schedule
        (factor (step + 1) / warm-up, then sqrt(warm-up / (step + 1)))."""
        warmup = self.num_warmup_steps or max(1, round(self.warmup_fraction * num_training_steps))

        def factor(step: int) -> float:
            if step < warmup:
                return (step + 1) / warmup
            return math.sqrt(warmup / (step + 1))

        return LambdaLR(optimizer, factor)


@PreTrainedConfig.register_subclass("get")
@dataclass
class GETConfig(PreTrainedConfig):
    """One token per joint slot; the transformer's attention is biased by the hand's graph.

    The fields are ``--policy.*`` flags (comments below give units); ``preset`` fills the unset sizes.
    ``__post_init__`` resolves ``use_amp`` and raises ValueError, naming the flag, on an unknown preset,
    ``dim_model`` not divisible by ``n_heads``, ``history`` < 1, a dropout outside [0, 1), a negative
    ``state_noise`` or weight decay, or ``fk_loss_unit_m`` <= 0.
    """

    preset: str = "paper"               # "paper" or "small": the sizes below when left unset
    dim_model: int | None = None
    n_layers: int | None = None
    n_heads: int | None = None
    dim_feedforward: int | None = None
    dropout: float = 0.1                # in every layer (attention and feed-forward)
    # Regularisers for new graphs, each chosen on validation hands (docs/policy.md). GET-Zero: dropout
    # 0.1 after the token embedding; a joint-angle noise hook (off by default there).
    embedding_dropout: float = 0.0      # on the embedded tokens
    state_noise: float = 0.0            # rad, std of Gaussian noise on the observed joint angles, training only
    history: int = 6                    # steps of phase, joint angle and PD target per token (paper: 6)
    spatial_bias: bool = True           # SE: learned bias per shortest-path distance
    parent_child_bias: bool = True      # PE: learned bias per parent / child distance
    self_model: bool = True             # SL: forward-kinematics head, loss weight fk_loss_weight
    dfs_encoding: bool = False          # ET+DFS: learned embedding of the joint's position in DFS order
    fk_loss_weight: float = 2.0
    # The FK error is squared in this unit (m). In metres (GET-Zero's) a trained FK error of a few mm
    # squared is ~1,000x below the action MSE, so the self-modelling loss barely acts; 0.01 (cm) puts it
    # at the action error's order, but an untrained FK head then dominates the first steps.
    fk_loss_unit_m: float = 1.0
    # LeRobot's flag: bf16 autocast for training (lerobot-train) and inference (GETPolicy itself). Unset,
    # it is on where bf16 pays, measured: CUDA, or a CPU that multiplies bf16 in hardware with
    # dim_model >= 512 (paper: 2.2x fp32); the small preset's matmuls are too small (overhead-bound).
    use_amp: bool | None = None
    bias_init_std: float = 0.02
    hands: dict[str, dict] = field(default_factory=dict)  # specs of non-family hands (filled from the dataset)

    optimizer_lr: float = 1.5e-4
    optimizer_betas: tuple[float, float] = (0.9, 0.98)
    optimizer_grad_clip_norm: float = 1.0
    optimizer_weight_decay: float = 0.0
    warmup_fraction: float = 0.15

    normalization_mapping: dict[str, NormalizationMode] = field(default_factory=lambda: {
        # GET-Zero feeds raw values (angles normalised by joint limits inside the tokens), actions in [-1, 1].
        "STATE": NormalizationMode.IDENTITY, "ACTION": NormalizationMode.IDENTITY})

    def __post_init__(self):
        super().__post_init__()
        if self.preset not in PRESETS:
            raise ValueError(f"policy.preset must be one of {', '.join(PRESETS)}, got {self.preset!r}")
        for key, value in PRESETS[self.preset].items():
            if getattr(self, key) is None:
                setattr(self, key, value)
        on_cpu = self.device == "cpu"
        if self.use_amp is None:
            self.use_amp = not on_cpu or (native_bf16() and self.dim_model >= 512)
        elif self.use_amp and on_cpu and not native_bf16():
            self.use_amp = False  # emulated bf16 is slower than fp32
        if self.dim_model % self.n_heads:
            raise ValueError(f"policy.dim_model {self.dim_model} must be divisible by policy.n_heads {self.n_heads}")
        if self.history < 1:
            raise ValueError(f"policy.history must be >= 1, got {self.history}")
        if not (0 <= self.dropout < 1 and 0 <= self.embedding_dropout < 1):
            raise ValueError(f"policy.dropout and policy.embedding_dropout must be in [0, 1), got {self.dropout} "
                             f"and {self.embedding_dropout}")
        if self.state_noise < 0 or self.optimizer_weight_decay < 0 or self.fk_loss_unit_m <= 0:
            raise ValueError(f"policy.state_noise and policy.optimizer_weight_decay must be >= 0 and "
                             f"policy.fk_loss_unit_m > 0, got {self.state_noise}, {self.optimizer_weight_decay}, "
                             f"{self.fk_loss_unit_m}")

    def variant(self) -> str:
        """Returns: the :data:`ABLATIONS` row these four flags make (``"GET"``, ``"ET+SL"``, ...) or ``"custom"``."""
        flags = {k: getattr(self, k) for k in ABLATIONS["GET"]}
        return next((name for name, f in ABLATIONS.items() if f == flags), "custom")

    def validate_features(self) -> None:
        """Raises: ValueError if the input features lack a demo-schema key or the output lacks ``action``."""
        missing = [k for k in STATE_KEYS if k not in self.input_features]
        if missing or "action" not in self.output_features:
            raise ValueError(f"GET needs the lerobot_get demo schema; missing input features {missing}"
                             + ("" if "action" in self.output_features else " and the 'action' output"))

    def get_optimizer_preset(self) -> AdamConfig:
        """Returns: Adam with the ``optimizer_*`` fields (GET-Zero: lr 1.5e-4, betas (0.9, 0.98))."""
        return AdamConfig(lr=self.optimizer_lr, betas=self.optimizer_betas, weight_decay=self.optimizer_weight_decay,
                          grad_clip_norm=self.optimizer_grad_clip_norm)

    def get_scheduler_preset(self) -> InverseSqrtWithWarmupSchedulerConfig:
        """Returns: GET-Zero's inverse-sqrt schedule after ``warmup_fraction`` of linear warm-up."""
        return InverseSqrtWithWarmupSchedulerConfig(warmup_fraction=self.warmup_fraction)

    @property
    def observation_delta_indices(self) -> None:
        """None: LeRobot's loader gives single frames."""
        # single frames from LeRobot's loader; GETPolicy gathers their history windows in memory
        # (lerobot_get.datasets.history), 25x cheaper a sample than LeRobot's per-sample window query
        return None

    @property
    def action_delta_indices(self) -> None:
        """None: one action per frame (no chunks)."""
        return None

    @property
    def reward_delta_indices(self) -> None:
        """None: no reward input."""
        return None


def demo_schema_config(preset: str = "paper", device: str = "cpu", **overrides) -> GETConfig:
    """A ``GETConfig`` whose features are the lerobot_get demo schema (what ``lerobot-train`` fills in from a
    demo dataset), for building a policy without one.

    Args:
        preset: ``"paper"`` or ``"small"``.
        device: torch device of the policy.
        overrides: any other ``GETConfig`` fields.

    Returns:
        The config (not pushed to the Hub).
    """
    return GETConfig(preset=preset, device=device, push_to_hub=False,
                     input_features={k: PolicyFeature(FeatureType.STATE, s) for k, s in OBSERVATION_FEATURES.items()},
                     output_features={ACTION: PolicyFeature(FeatureType.ACTION, ACTION_SHAPE)}, **overrides)
