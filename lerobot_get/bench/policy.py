"""``lerobot-get bench policy``: GET training throughput against the machine's matmul peak and an
``nn.TransformerEncoder`` reference, the end-to-end data path of ``lerobot-train``, ``select_action`` latency.

Every number of one call comes from the same process on the same machine, GET and the reference timed
in alternating rounds, so their ratio holds on a loaded machine; absolute rates depend on the CPU
(``cpu_flags`` says which vector and matrix units it has) and on what else runs.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.utils.flop_counter import FlopCounterMode

from lerobot_get.conventions import SLOTS
from lerobot_get.hands import get_hand, hand_code, split_ids
from lerobot_get.machine import cpu_flags, native_bf16
from lerobot_get.policies.get.configuration_get import GETConfig, demo_schema_config
from lerobot_get.policies.get.modeling_get import GETPolicy, tokens
from lerobot_get.policies.get.structure import HandBank

PRECISIONS = {"fp32": torch.float32, "bf16": torch.bfloat16}
SYNTHETIC_FRAMES = 20000  # the end-to-end loop's dataset when none is given


class ReferenceEncoder(nn.Module):
    """The straightforward build: ``nn.TransformerEncoder`` with one (B*heads, N, N) float mask for all layers."""

    def __init__(self, config: GETConfig):
        super().__init__()
        self.heads = config.n_heads
        width = 4 * config.history + 6
        self.embed = nn.Sequential(nn.LayerNorm(width), nn.Linear(width, config.dim_model))
        layer = nn.TransformerEncoderLayer(config.dim_model, config.n_heads, config.dim_feedforward, config.dropout,
                                           batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, config.n_layers, enable_nested_tensor=False)
        self.head = nn.Linear(config.dim_model, 1)

    def forward(self, x: torch.Tensor, mask3d: torch.Tensor) -> torch.Tensor:
        return self.head(self.encoder(self.embed(x), mask=mask3d))[..., 0]


def _timed(step, seconds: float) -> float:
    """Seconds per call of ``step`` (after one warm-up call), over at least ``seconds``."""
    return _timed_wall_cpu(step, seconds)[0]


def _timed_wall_cpu(step, seconds: float) -> tuple[float, float]:
    """Wall and process CPU seconds per call of ``step`` (after one warm-up call), over at least ``seconds``."""
    step()
    n, start, cpu = 0, time.perf_counter(), time.process_time()
    while (elapsed := time.perf_counter() - start) < seconds or n < 3:
        step()
        n += 1
    return elapsed / n, (time.process_time() - cpu) / n


def matmul_gflops(m: int, k: int, n: int, dtype: torch.dtype, seconds: float = 1.0) -> float:
    """GFLOP/s of (m, k) @ (k, n) in ``dtype``."""
    a, b = torch.randn(m, k).to(dtype), torch.randn(k, n).to(dtype)
    return 2 * m * k * n / _timed(lambda: a @ b, seconds) / 1e9


def history_batch(batch_size: int, history: int, ids: list[str] | None = None,
                  seed: int = 0) -> dict[str, torch.Tensor]:
    """A batch in the training layout (history windows), hands drawn round-robin from ``ids`` (train split)."""
    ids = ids or split_ids("train")
    g = torch.Generator().manual_seed(seed)
    codes = torch.tensor([float(hand_code(ids[i % len(ids)])) for i in range(batch_size)])
    rows = HandBank()(codes)
    mask = rows["mask"].float()
    lower, span = rows["lower"][:, None], (rows["upper"] - rows["lower"])[:, None]
    q = (lower + span * torch.rand(batch_size, history, SLOTS, generator=g)) * mask[:, None]
    return {"observation.state": q, "observation.pd_target": q * 0.9,
            "observation.phase": torch.rand(batch_size, history, 2, generator=g),
            "observation.joint_mask": mask,
            "observation.hand_index": codes[:, None, None].expand(-1, history, 1).clone(),
            "action": (torch.rand(batch_size, SLOTS, generator=g) * 2 - 1) * mask}


def _train_step(policy: GETPolicy, optimizer: torch.optim.Optimizer, batch: dict):
    def step():
        loss, _ = policy.forward(batch)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return step


def training_flops(policy: GETPolicy, batch: dict) -> float:
    """FLOPs of one training step (forward + backward) on ``batch``, counted by torch's FlopCounterMode."""
    with FlopCounterMode(display=False) as counter:
        loss, _ = policy.forward(batch)
        loss.backward()
    policy.zero_grad()
    return float(counter.get_total_flops())


def _reference_step(config: GETConfig, batch: dict):
    """One training step of the fp32 reference encoder learning the same graph bias tables (Adam)."""
    policy = GETPolicy(config).train()
    reference = ReferenceEncoder(config).train()
    optimizer = torch.optim.Adam([*reference.parameters(), *policy.model.attention_bias.parameters()])
    rows = policy.bank(batch["observation.hand_index"][:, -1, 0])
    x = tokens(rows, batch["observation.state"], batch["observation.pd_target"], batch["observation.phase"])
    b = len(x)

    def step():
        # one mask for all layers, expanded to the 3-D per-head mask nn.MultiheadAttention takes
        mask = policy.model.attention_bias(rows["spd"], rows["parent_distance"], rows["child_distance"],
                                           rows["mask"])[0].transpose(0, 1)  # (B, heads|1, N|1, N)
        mask3d = mask.expand(-1, config.n_heads, SLOTS, -1).reshape(b * config.n_heads, SLOTS, SLOTS)
        loss = ((reference(x, mask3d) - batch["action"]) ** 2).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return step


def select_action_ms(config: GETConfig, calls: int = 200) -> tuple[float, float]:
    """p50, p99 of one-frame ``select_action`` (ms), hand 001, after warm-up."""
    policy = GETPolicy(config).eval()
    hand = get_hand("001")
    mask = torch.zeros(1, SLOTS)
    mask[0, [int(j) for j in hand.joint_names]] = 1
    frame = {"observation.state": torch.rand(1, SLOTS) * mask, "observation.pd_target": torch.rand(1, SLOTS) * mask,
             "observation.phase": torch.rand(1, 2), "observation.joint_mask": mask,
             "observation.hand_index": torch.ones(1, 1)}
    times = []
    with torch.inference_mode():
        for _ in range(calls + 10):
            start = time.perf_counter()
            policy.select_action(frame)
            times.append(time.perf_counter() - start)
    times = np.array(times[10:]) * 1000
    return float(np.percentile(times, 50)), float(np.percentile(times, 99))


def bench_preset(preset: str, batch_size: int = 256, seconds: float = 10.0, peak_gflops: float | None = None,
                 rounds: int = 4) -> dict:
    """GET's training samples/s per precision this CPU runs (the config's default first) against the fp32
    reference, then FLOP/s and ``select_action`` latency.

    Args:
        preset: ``paper`` or ``small``.
        batch_size: samples per step, hands drawn round-robin from the train split.
        seconds: measuring time per configuration, split over ``rounds`` alternating rounds (GET, then the
            reference, in every round); rates are the rounds' medians and ``speedup_vs_reference`` the
            median of the per-round ratios, so load that drifts between rounds cancels.
        peak_gflops: the machine's best matmul GFLOP/s, for ``fraction_of_peak``.

    Returns:
        Rates (samples/s of wall time, and per second of process CPU time: the share of the cores this
        process got), the speed-ups, FLOPs per sample, parameters, ``select_action`` p50 / p99 (ms).
    """
    default = demo_schema_config(preset)
    precisions = ["bf16", "fp32"] if default.use_amp else ["fp32", "bf16"]
    # a precision this CPU does not run (bf16 without bf16 matmul: GETConfig turns it off) is not measured
    precisions = [p for p in precisions if demo_schema_config(preset, use_amp=p == "bf16").use_amp == (p == "bf16")]
    batch = history_batch(batch_size, default.history)
    steps = {}
    for name in precisions:
        torch.manual_seed(0)
        policy = GETPolicy(demo_schema_config(preset, use_amp=name == "bf16")).train()
        steps[name] = _train_step(policy, torch.optim.Adam(policy.parameters()), batch)
        if name == precisions[0]:
            flops = training_flops(policy, batch) / batch_size
            parameters = sum(p.numel() for p in policy.model.parameters())
    steps["reference"] = _reference_step(default, batch)
    wall, cpu = {name: [] for name in steps}, {name: [] for name in steps}
    for _ in range(rounds):
        for name, step in steps.items():
            wall_s, cpu_s = _timed_wall_cpu(step, seconds / rounds)
            wall[name].append(batch_size / wall_s)
            cpu[name].append(batch_size / cpu_s)
    wall, cpu = ({k: np.array(v) for k, v in d.items()} for d in (wall, cpu))
    rate = float(np.median(wall[precisions[0]]))
    p50, p99 = select_action_ms(default)
    result: dict = {"precision": precisions[0], "batch_size": batch_size, "rounds": rounds,
                    "train_samples_per_s": round(rate, 1), "parameters": parameters}
    result.update({f"train_samples_per_s_{name}": round(float(np.median(wall[name])), 1) for name in precisions})
    result.update(reference_samples_per_s=round(float(np.median(wall["reference"])), 1),
                  speedup_vs_reference=round(float(np.median(wall[precisions[0]] / wall["reference"])), 3),
                  speedup_vs_reference_per_round=[round(float(r), 3) for r in wall[precisions[0]] / wall["reference"]],
                  train_samples_per_cpu_s=round(float(np.median(cpu[precisions[0]])), 1),
                  reference_samples_per_cpu_s=round(float(np.median(cpu["reference"])), 1),
                  speedup_vs_reference_cpu_time=round(float(np.median(cpu[precisions[0]] / cpu["reference"])), 3),
                  train_gflop_per_sample=round(flops / 1e9, 4), train_gflops=round(flops * rate / 1e9, 1),
                  select_action_ms_p50=round(p50, 3), select_action_ms_p99=round(p99, 3))
    if peak_gflops:
        result["fraction_of_peak"] = round(result["train_gflops"] / peak_gflops, 3)
    return result


def synthetic_demos(root: Path, frames: int = SYNTHETIC_FRAMES, episode_steps: int = 400) -> Path:
    """A demo dataset of random frames in the schema (train-split hands, one per episode): the loader's
    cost does not depend on the values."""
    from lerobot_get.datasets.collect import write_part

    ids = split_ids("train")
    hands = [get_hand(ids[e % len(ids)]) for e in range(frames // episode_steps)]
    episodes = []
    for e, hand in enumerate(hands):
        batch = history_batch(episode_steps, 1, [hand.id], seed=e)
        episodes.append({k: (v if k in ("action", "observation.joint_mask") else v[:, 0]).numpy()
                         for k, v in batch.items()})
    write_part(root, "local/bench", hands, episodes)
    return root


def end_to_end(root: Path, preset: str, batch_size: int, seconds: float) -> dict:
    """``lerobot-train``'s loop on a demo dataset: LeRobot's dataset and DataLoader (num_workers 0), the
    policy's preprocessor, then forward / backward / step; seconds per step in each part."""
    from lerobot.datasets import LeRobotDataset
    from lerobot.datasets.dataset_metadata import LeRobotDatasetMetadata
    from lerobot.datasets.factory import resolve_delta_timestamps

    from lerobot_get.policies.get.processor_get import make_get_pre_post_processors

    config = demo_schema_config(preset)
    meta = LeRobotDatasetMetadata("local/" + root.name, root=root)
    dataset = LeRobotDataset("local/" + root.name, root=root, delta_timestamps=resolve_delta_timestamps(config, meta))
    policy = GETPolicy(config, dataset_meta=dataset.meta).train()
    preprocessor, _ = make_get_pre_post_processors(config, dataset.meta.stats)
    optimizer = torch.optim.Adam(policy.parameters())
    loader = iter(torch.utils.data.DataLoader(dataset, batch_size=batch_size, shuffle=True, num_workers=0,
                                              drop_last=True))
    data_s, update_s = [], []
    start = time.perf_counter()
    while time.perf_counter() - start < seconds or len(data_s) < 4:
        t0 = time.perf_counter()
        batch = preprocessor(next(loader))
        t1 = time.perf_counter()
        _train_step(policy, optimizer, batch)()
        data_s.append(t1 - t0)
        update_s.append(time.perf_counter() - t1)
    data, update = float(np.mean(data_s[1:])), float(np.mean(update_s[1:]))  # the first step warms up
    return {"batch_size": batch_size, "data_s": round(data, 4), "updt_s": round(update, 4),
            "data_over_updt": round(data / update, 3), "samples_per_s": round(batch_size / (data + update), 1),
            "fraction_of_model_only": round(update / (data + update), 3)}


def bench_policy(seconds: float = 10.0, batch_size: int = 256, dataset: str | Path | None = None,
                 end_to_end_batches: tuple[int, ...] = (64, 256)) -> dict:
    """The whole benchmark: matmul peaks, both presets, the end-to-end data path (small preset)."""
    shape_tokens = batch_size * 13  # ~ the train split's mean joint count per sample, packed
    peaks = {}
    for name, dtype in PRECISIONS.items():
        peaks[name] = {"2048x2048x2048": round(matmul_gflops(2048, 2048, 2048, dtype), 1)}
        for preset in ("paper", "small"):
            d = demo_schema_config(preset).dim_model
            gflops = matmul_gflops(shape_tokens, d, 3 * d, dtype)
            peaks[name][f"{preset}_qkv_{shape_tokens}x{d}x{3 * d}"] = round(gflops, 1)
    native = ["fp32"] + (["bf16"] if native_bf16() else [])
    best_peak = max(v for p in native for v in peaks[p].values())  # the best this machine showed
    result = {"device": "cpu", "cpu_flags": cpu_flags(), "native_bf16": native_bf16(),
              "torch_threads": torch.get_num_threads(), "peak_gflops": peaks, "best_native_peak_gflops": best_peak,
              "presets": {p: bench_preset(p, batch_size, seconds, best_peak) for p in ("paper", "small")}}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(dataset) if dataset else synthetic_demos(Path(tmp) / "bench_demos")
        result["end_to_end"] = {"dataset": str(dataset) if dataset else f"synthetic ({SYNTHETIC_FRAMES} frames)",
                                "preset": "small",
                                "runs": [end_to_end(root, "small", b, seconds) for b in end_to_end_batches]}
    return result
