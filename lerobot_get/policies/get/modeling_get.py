"""GETPolicy: one token per joint, attention biased by the hand's graph, a forward-kinematics head.

``GETModel`` is tensors in, tensors out; ``GETPolicy`` wraps it for LeRobot: it tokenises the demo
schema, keeps each env's history, computes the losses. The graph bias (GET-Zero Sec. III-B) is
:class:`~lerobot_get.policies.get.structure.GraphAttentionBias`, beside the hand tensors it reads.
"""

import copy
import logging
import math

import torch
import torch.nn.functional as F
from lerobot.policies.pretrained import PreTrainedPolicy
from torch import Tensor, nn

from lerobot_get.conventions import SLOTS
from lerobot_get.datasets.history import HISTORY_KEYS, HistoryWindows
from lerobot_get.policies.get.configuration_get import GETConfig
from lerobot_get.policies.get.structure import FIXED_FEATURES, GraphAttentionBias, HandBank, joint_positions, tokens

FEATURE_DESCRIPTIONS = {"observation.state": "joint angles (rad), 16 motor-id slots",
                        "observation.pd_target": "PD targets (rad)", "observation.phase": "sin, cos of the 2 s clock",
                        "observation.joint_mask": "1 where the hand has the motor",
                        "observation.hand_index": "which hand (GET-Zero id or user-hand code)",
                        "action": "delta PD target per motor, in [-1, 1]"}


def _cpu_keep_scale(x: Tensor, p: float) -> Tensor:
    """Dropout's factor for ``x`` on a CPU: 0 where dropped, 1 / P(keep) elsewhere, same shape, x's dtype.

    ``bernoulli_`` spends one draw and a float compare per element (half a small-preset training step's
    non-matmul time); here each 64-bit draw of torch's generator (63 random bits) gives four elements,
    each comparing 15 of its bits with a threshold. P(drop) is ``p`` rounded to a multiple of 2^-15
    (0.1 -> 0.100006), and the kept elements are scaled by that exact probability's inverse, so the
    output's expectation is the input, as with ``nn.Dropout``.
    """
    n, dropped = x.numel(), round(p * 32768)
    bits = torch.empty((n + 3) // 4, dtype=torch.int64, device=x.device).random_()
    lanes = (bits & 0x7FFF7FFF7FFF7FFF).view(torch.int16)  # four 15-bit uniform lanes a draw
    keep = (lanes[:n] >= dropped).view(x.shape)
    return torch.where(keep, 32768 / (32768 - dropped), 0.0).to(x.dtype)


class Dropout(nn.Dropout):
    """``nn.Dropout`` (same arguments, no parameters) whose CPU mask costs a quarter of the random draws
    (:func:`_cpu_keep_scale`); other devices use torch's own kernel."""

    def forward(self, x: Tensor) -> Tensor:
        """Args: x, any shape. Returns: x's shape; in training, elements dropped with probability ``p``,
        the rest scaled by 1 / P(keep); x itself in eval mode or with ``p`` 0."""
        if not self.training or self.p == 0:
            return x
        if x.device.type != "cpu":
            return F.dropout(x, self.p, training=True)
        return x * _cpu_keep_scale(x, self.p)


class EncoderLayer(nn.Module):
    """Pre-LayerNorm transformer layer over packed tokens (only the joints a hand has).

    The per-token maps (norms, QKV, output, feed-forward), nearly all the FLOPs, run on the packed
    (T, d) tokens; only attention sees the (B, N) layout, heads-major: q, k and v are scattered once
    into a (3 heads, B * N, head dim) tensor, so every head of every sample is one batched matmul on
    views, with the float mask (bias + padding) added in the same call (``baddbmm``).

    Args:
        dim, heads, feedforward: the token width d, attention heads (d divisible by them), feed-forward width.
        dropout: the dropout probability after attention, in attention and in the feed-forward block.
    """

    def __init__(self, dim: int, heads: int, feedforward: int, dropout: float):
        super().__init__()
        self.heads = heads
        self.norm_attention, self.norm_feedforward = nn.LayerNorm(dim), nn.LayerNorm(dim)
        self.qkv, self.out = nn.Linear(dim, 3 * dim), nn.Linear(dim, dim)
        self.feedforward = nn.Sequential(nn.Linear(dim, feedforward), nn.ReLU(), Dropout(dropout),
                                         nn.Linear(feedforward, dim))
        self.drop = Dropout(dropout)
        self.attention_dropout = Dropout(dropout)

    def attend(self, qkv: Tensor, attn_mask: Tensor, slots: Tensor) -> Tensor:
        """Multi-head attention of packed tokens.

        Args:
            qkv: (T, 3 * d) packed query, key, value projections.
            attn_mask: (heads|1, B, N|1, N) float mask added to the logits.
            slots: (T,) index of each token in B * N.

        Returns:
            (T, d) attended values, packed.
        """
        t, h = qkv.shape[0], self.heads
        c = qkv.shape[1] // (3 * h)
        b, n = attn_mask.shape[1], attn_mask.shape[-1]
        padded = qkv.new_zeros(3 * h, b * n, c).index_copy_(1, slots, qkv.view(t, 3 * h, c).transpose(0, 1))
        q, k, v = padded.view(3, h * b, n, c).unbind(0)  # absent joints: zero q, k, v
        mask = attn_mask.to(q.dtype).expand(h, b, n, n).reshape(h * b, n, n)
        probs = torch.softmax(torch.baddbmm(mask, q, k.transpose(1, 2), alpha=1 / math.sqrt(c)), -1)
        attended = torch.bmm(self.attention_dropout(probs), v).view(h, b * n, c).index_select(1, slots)
        return attended.transpose(0, 1).reshape(t, h * c)

    def forward(self, x: Tensor, attn_mask: Tensor, slots: Tensor) -> Tensor:
        """One layer on packed tokens.

        Args:
            x: (T, d) packed tokens, T the joints of all B hands.
            attn_mask: (heads|1, B, N|1, N) float mask added to the logits (:class:`GraphAttentionBias`).
            slots: (T,) int index of each token in B * N.

        Returns:
            (T, d) the tokens after attention and feed-forward, each with its residual.
        """
        x = x + self.drop(self.out(self.attend(self.qkv(self.norm_attention(x)), attn_mask, slots)))
        return x + self.drop(self.feedforward(self.norm_feedforward(x)))


class GETModel(nn.Module):
    """Tokens (B, N, F) + the hands' structure -> per-token action (B, N) and joint position (B, N, 3);
    N is the 16 motor-id slots, F = 4 * history + 6 (:func:`~lerobot_get.policies.get.structure.tokens`).

    Args:
        config: sizes (``dim_model``, ``n_layers``, ``n_heads``, ``dim_feedforward``, ``history``), dropouts,
            ablation flags (``spatial_bias``, ``parent_child_bias``, ``self_model``, ``dfs_encoding``).
    """

    def __init__(self, config: GETConfig):
        super().__init__()
        token_dim = 4 * config.history + FIXED_FEATURES
        d = config.dim_model
        self.token_norm = nn.LayerNorm(token_dim)
        self.embed = nn.Linear(token_dim, d)
        self.embedding_dropout = Dropout(config.embedding_dropout)
        self.dfs_embedding = nn.Embedding(SLOTS, d) if config.dfs_encoding else None
        self.attention_bias = GraphAttentionBias(config.n_layers, config.n_heads, config.spatial_bias,
                                                 config.parent_child_bias, config.bias_init_std)
        self.layers = nn.ModuleList(EncoderLayer(d, config.n_heads, config.dim_feedforward, config.dropout)
                                    for _ in range(config.n_layers))
        self.final_norm = nn.LayerNorm(d)
        self.action_head = nn.Linear(d, 1)
        self.fk_head = nn.Linear(d, 3) if config.self_model else None

    def structure(self, mask: Tensor, spd: Tensor, parent_distance: Tensor, child_distance: Tensor,
                  dfs_position: Tensor) -> dict:
        """What the hands of a batch fix, whatever the tokens: packing index, attention masks, DFS rows.

        Args:
            mask: (B, N) bool, the joints each hand has.
            spd, parent_distance, child_distance: (B, N, N) int graph matrices.
            dfs_position: (B, N) int position of each joint in the DFS order.

        Returns:
            ``mask``; ``slots`` (T,) the index in B * N of each present joint; ``dfs`` (T, d) DFS embeddings
            or None; ``attn_masks``, one float mask per layer (:meth:`GraphAttentionBias.forward`).
        """
        slots = mask.reshape(-1).nonzero()[:, 0]
        dfs = self.dfs_embedding(dfs_position.reshape(-1)[slots]) if self.dfs_embedding is not None else None
        return {"mask": mask, "slots": slots, "dfs": dfs,
                "attn_masks": self.attention_bias(spd, parent_distance, child_distance, mask)}

    def encode(self, tokens: Tensor, structure: dict) -> tuple[Tensor, Tensor | None]:
        """The encoder and heads on a batch whose structure :meth:`structure` computed.

        Args:
            tokens: (B, N, F) float tokens.
            structure: :meth:`structure`'s dict for the same B hands.

        Returns:
            (B, N) action in [-1, 1] units (delta PD target per slot) and (B, N, 3) joint positions in the
            palm frame (m; None without the self-model head), both fp32 and zero on absent joints.
        """
        mask, slots = structure["mask"], structure["slots"]
        b, n = mask.shape
        x = self.embed(self.token_norm(tokens.reshape(b * n, -1).index_select(0, slots)))
        if structure["dfs"] is not None:
            x = x + structure["dfs"]
        x = self.embedding_dropout(x)
        for layer, attn_mask in zip(self.layers, structure["attn_masks"], strict=True):
            x = layer(x, attn_mask, slots)
        with torch.autocast(x.device.type, enabled=False):  # heads in fp32: bf16 would round joint positions to ~0.4 mm
            x = self.final_norm(x.float())
            action = self.action_head(x)
            fk = self.fk_head(x) if self.fk_head is not None else None
        action = action.new_zeros(b * n).index_copy(0, slots, action[:, 0]).view(b, n)
        if fk is None:
            return action, None
        return action, fk.new_zeros(b * n, 3).index_copy(0, slots, fk).view(b, n, 3)

    def forward(self, tokens: Tensor, mask: Tensor, spd: Tensor, parent_distance: Tensor, child_distance: Tensor,
                dfs_position: Tensor) -> tuple[Tensor, Tensor | None]:
        """:meth:`encode` of ``tokens`` (B, N, F) with the structure of :meth:`structure`'s arguments."""
        return self.encode(tokens, self.structure(mask, spd, parent_distance, child_distance, dfs_position))


def _last_codes(hand_index: Tensor) -> Tensor:
    return hand_index.reshape(hand_index.shape[0], -1)[:, -1]


class GETPolicy(PreTrainedPolicy):
    """LeRobot's ``--policy.type=get``: :class:`GETModel` on the demo schema, with each env's history.

    Training (``forward``) takes single frames with their dataset ``index`` (history windows gathered in
    memory) or (B, H, ...) windows; acting (``select_action``) takes one frame per env and keeps the last
    ``history`` frames itself. Inputs: ``observation.state`` and ``observation.pd_target`` (B, 16) rad,
    ``observation.phase`` (B, 2), ``observation.hand_index`` (B, 1) hand codes; output (B, 16) delta PD
    targets in [-1, 1] (:data:`FEATURE_DESCRIPTIONS`).

    Args:
        config: the :class:`GETConfig` (its ``hands`` gains the dataset's non-family hands).
        dataset_meta: LeRobot's dataset metadata (``lerobot-train`` passes it); with a local ``root`` the
            policy loads that dataset's frames for history windows and its user hands.
    """

    config_class = GETConfig
    name = "get"

    def __init__(self, config: GETConfig, dataset_meta=None, **kwargs):
        super().__init__(config)
        config.validate_features()
        self.windows: HistoryWindows | None = None
        if dataset_meta is not None and getattr(dataset_meta, "root", None) is not None:
            from lerobot.datasets import LeRobotDataset

            from lerobot_get.datasets.embodiments import read_embodiments

            for hand_id, hand in read_embodiments(dataset_meta.root).hands.items():
                if not hand_id.isdigit():  # family hands resolve by id anywhere
                    config.hands.setdefault(hand_id, hand.to_dict())
            # lerobot-train's loader gives single frames (no observation_delta_indices, 25x cheaper a
            # sample); forward gathers their history windows from this in-memory copy
            self.windows = HistoryWindows.from_dataset(LeRobotDataset(dataset_meta.repo_id, root=dataset_meta.root))
            logging.info(f"GET: {len(self.windows)} frames of {dataset_meta.root} in memory for history windows "
                         f"({self.windows.nbytes / 2**20:.0f} MiB)")
        self.bank = HandBank(config.hands)
        self.model = GETModel(config)
        self._structures: dict[tuple, tuple[dict, dict]] = {}
        self._inference: tuple[tuple, GETModel] | None = None
        self.reset()

    def get_optim_params(self) -> dict:
        """Returns: every parameter, one group (LeRobot builds the optimiser preset on it)."""
        return self.parameters()

    def reset(self) -> None:
        """Forget every env's history (LeRobot calls it at an episode's start)."""
        self._history: dict[str, Tensor] | None = None
        self._flush: list[int] = []

    def reset_envs(self, envs) -> None:
        """New episodes in ``envs`` (indices into the batch): their history restarts from their next frame."""
        self._flush.extend(int(e) for e in envs)

    def _inference_key(self) -> tuple | None:
        """None while training or when gradients are wanted; otherwise what cached inference state
        depends on: the weights' versions (optimiser steps and load_state_dict bump them) and device."""
        if self.training or torch.is_grad_enabled():
            return None
        parameters = list(self.model.parameters())
        return parameters[0].device, tuple(p._version for p in parameters)

    def _hands(self, codes: Tensor, key: tuple | None) -> tuple[dict, dict]:
        """The hands' rows and the model's structure for them, cached per hand set at inference, so
        a rollout computes them once."""
        def compute() -> tuple[dict, dict]:
            rows = self.bank(codes)
            return rows, self.model.structure(rows["mask"], rows["spd"], rows["parent_distance"],
                                              rows["child_distance"], rows["dfs_position"])

        if key is None:
            return compute()
        key = (tuple(codes.round().long().tolist()), *key)
        if key not in self._structures:
            if len(self._structures) >= 16:
                self._structures.clear()
            self._structures[key] = compute()
        return self._structures[key]

    def _encoder(self, key: tuple | None) -> GETModel:
        """The model for this call. At inference with use_amp, a copy whose linear weights are cast to
        bf16 once: autocast would re-cast every weight on every call, most of a one-frame call's time."""
        if key is None or not self.config.use_amp:
            return self.model
        if self._inference is None or self._inference[0] != key:
            model = copy.deepcopy(self.model)
            for module in [model.embed, *model.layers.modules()]:  # the heads run in fp32
                if isinstance(module, nn.Linear):
                    module.to(torch.bfloat16)
            self._inference = key, model
        return self._inference[1]

    def _history_batch(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """Inputs with history (B, H, ...): as given, or gathered for lerobot-train's single frames."""
        h = self.config.history
        if batch["observation.state"].dim() == 3:
            return {k: batch[k][:, -h:] for k in HISTORY_KEYS}
        if self.windows is None or "index" not in batch:
            raise ValueError("GET trains on history windows: batches need (B, H, 16) observations, "
                             "or single frames with their dataset 'index' from a policy built with that dataset's meta "
                             "(as lerobot-train does)")
        device = batch["observation.state"].device
        return {k: v.to(device) for k, v in self.windows.windows(batch["index"], h).items()}

    def _predict(self, batch: dict[str, Tensor]) -> tuple[Tensor, Tensor | None, dict[str, Tensor]]:
        """Actions (B, 16), FK (B, 16, 3) and the hands' rows from inputs with history (B, H, ...)."""
        key = self._inference_key()
        rows, structure = self._hands(_last_codes(batch["observation.hand_index"]), key)
        x = tokens(rows, batch["observation.state"], batch["observation.pd_target"], batch["observation.phase"])
        with torch.autocast(x.device.type, dtype=torch.bfloat16, enabled=self.config.use_amp):
            action, fk = self._encoder(key).encode(x, structure)  # fp32 out: the heads run in fp32
        return action, fk, rows

    def forward(self, batch: dict[str, Tensor], reduction: str = "mean") -> tuple[Tensor, dict]:
        """The training loss: action MSE over the hand's joints plus ``fk_loss_weight`` x the FK MSE.

        Args:
            batch: single frames (B, ...) with their dataset ``index``, or windows (B, H, ...), with
                ``action`` (B, 16) in [-1, 1].
            reduction: ``"mean"`` (a scalar) or anything else for the per-sample (B,) loss.

        Returns:
            The loss; logs ``action_mse`` and, with the self-model, ``fk_mm`` (mean joint position error, mm).
        """
        history = self._history_batch(batch)
        if self.training and self.config.state_noise > 0:  # the FK target below follows the noisy angles
            state = history["observation.state"]
            history = history | {"observation.state": state + self.config.state_noise * torch.randn_like(state)}
        action, fk, rows = self._predict(history)
        mask = rows["mask"].float()
        joints = mask.sum(1)
        target = batch["action"].reshape(action.shape)
        action_mse = ((action - target) ** 2 * mask).sum(1) / joints
        loss = action_mse
        logs = {"action_mse": action_mse.mean().item()}
        if fk is not None:
            with torch.autocast(action.device.type, enabled=False):  # the target in full precision
                true = joint_positions(rows, history["observation.state"][:, -1])
            error = ((fk - true) ** 2).sum(-1)  # m²
            fk_mse = (error * mask).sum(1) / (3 * joints * self.config.fk_loss_unit_m**2)  # in fk_loss_unit_m²
            loss = loss + self.config.fk_loss_weight * fk_mse
            logs["fk_mm"] = ((error.sqrt() * mask).sum() / mask.sum()).item() * 1000
        return (loss.mean() if reduction == "mean" else loss), logs

    def _with_history(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """Single frames (B, ...) -> history (B, H, ...): the env's last H frames, flushed at reset."""
        needed = ("observation.state", "observation.pd_target", "observation.phase", "observation.hand_index")
        missing = [k for k in needed if k not in batch]
        if missing:
            raise ValueError(f"GET's select_action needs the demo schema; missing {missing}. A robot's joint angles "
                             "become that schema in the checkpoint's preprocessor (get_robot_observation step): "
                             "call it through the saved processors, not the policy alone")
        frame = {"observation.state": batch["observation.state"],
                 "observation.pd_target": batch["observation.pd_target"],
                 "observation.phase": batch["observation.phase"],
                 "observation.hand_index": batch["observation.hand_index"].reshape(-1, 1)}
        h = self.config.history
        if self._history is None or self._history["observation.state"].shape[0] != frame["observation.state"].shape[0]:
            self._history = {k: v[:, None].repeat(1, h, *([1] * (v.dim() - 1))) for k, v in frame.items()}
        else:
            self._history = {k: torch.cat([self._history[k][:, 1:], v[:, None]], 1) for k, v in frame.items()}
            if self._flush:
                rows = torch.tensor(sorted(set(self._flush)), device=frame["observation.state"].device)
                for k, v in frame.items():
                    self._history[k][rows] = v[rows, None].expand_as(self._history[k][rows])
        self._flush = []
        return self._history

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """One frame per env in the demo schema (B, ...) -> (B, 16) delta PD targets in [-1, 1]."""
        return self._predict(self._with_history(batch))[0]

    def generate_model_card(self, dataset_repo_id, model_type, license, tags, cfg=None, dataset_meta=None):
        """LeRobot's card data and context (its arguments: dataset repo id, policy type, license, tags, train
        config, dataset meta), rendered with the repository's ``model_card.md``. Returns: a ``ModelCard``."""
        from importlib.resources import files

        from huggingface_hub import ModelCard, ModelCardData
        from lerobot.policies.pretrained import _build_card_context

        from lerobot_get.paths import MODEL_CARD

        template = MODEL_CARD if MODEL_CARD.is_file() else files("lerobot.templates") / "lerobot_modelcard_template.md"
        card_data = ModelCardData(license=license or "mit", library_name="lerobot", pipeline_tag="robotics",
                                  tags=sorted(set(tags or []) | {"robotics", "lerobot", model_type, "get-zero",
                                                                 "leap_hand"}),
                                  model_name=model_type, datasets=dataset_repo_id)
        context = _build_card_context(cfg, dataset_meta, self.config.input_features, self.config.output_features)
        c = self.config
        context |= {"policy_repo_id": c.repo_id, "variant": c.variant(), "history": c.history, "dim_model": c.dim_model,
                    "n_layers": c.n_layers, "n_heads": c.n_heads, "descriptions": FEATURE_DESCRIPTIONS}
        card = ModelCard.from_template(card_data, template_str=template.read_text(encoding="utf-8"), **context)
        return card

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """:meth:`select_action` as a chunk of one, (B, 1, 16): GET acts one step at a time."""
        return self.select_action(batch)[:, None]
