#!/usr/bin/env python
"""bf16 autocast against fp32 on the two accuracy checks of GETPolicy, same seeds, same budget in steps:
the FK-only experiment's error on new_graph hands (mm) and the BC loss on held-out demo episodes.
Prints one JSON object; with --out also writes it there.

    .venv/bin/python scripts/amp_accuracy.py --dataset DEMOS [--preset small|paper] [--seeds 2] [--bc-steps 1500]
        [--fk-minutes 1] [--out F.json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from lerobot_get.datasets.history import HistoryWindows
from lerobot_get.eval.fk_only import train_fk
from lerobot_get.policies.get.bench import policy_config
from lerobot_get.policies.get.modeling_get import GETPolicy


def bc_run(windows: HistoryWindows, validation: torch.Tensor, preset: str, seed: int, amp: bool, steps: int,
           batch_size: int, lr: float) -> dict:
    """Train with the lerobot-train loss and optimiser preset; held-out action MSE and FK error (mm)."""
    torch.manual_seed(seed)
    policy = GETPolicy(policy_config(preset, use_amp=amp, optimizer_lr=lr)).train()
    optimizer = torch.optim.Adam(policy.parameters(), lr=lr, betas=policy.config.optimizer_betas)
    scheduler = policy.config.get_scheduler_preset().build(optimizer, steps)
    train = torch.from_numpy(np.setdiff1d(windows.index.numpy(), validation.numpy()))
    g = torch.Generator().manual_seed(seed)
    start = time.perf_counter()
    for _ in range(steps):
        batch = windows.batch(train[torch.randint(len(train), (batch_size,), generator=g)], policy.config.history)
        loss, _ = policy.forward(batch)
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), policy.config.optimizer_grad_clip_norm)
        optimizer.step()
        scheduler.step()
    seconds = time.perf_counter() - start
    policy.eval()
    with torch.no_grad():
        logs = [policy.forward(windows.batch(chunk, policy.config.history))[1] for chunk in validation.split(2048)]
    return {"seed": seed, "validation_action_mse": round(float(np.mean([g["action_mse"] for g in logs])), 5),
            "validation_fk_mm": round(float(np.mean([g["fk_mm"] for g in logs])), 2), "train_s": round(seconds, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--preset", choices=["small", "paper"], default="small")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--bc-steps", type=int, default=1500)
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--lr", type=float, default=5e-4)
    parser.add_argument("--fk-minutes", type=float, default=1.0)
    parser.add_argument("--out")
    args = parser.parse_args()
    windows = HistoryWindows.from_root(args.dataset)
    starts = windows.episode_start.unique()
    held_out = starts[::10]  # every 10th episode
    validation = windows.index[torch.isin(windows.episode_start, held_out)]
    result = {"dataset": args.dataset, "preset": args.preset, "frames": len(windows),
              "validation_frames": len(validation),
              "bc": {"steps": args.bc_steps, "batch_size": args.batch_size, "lr": args.lr},
              "fk_only": {"minutes": args.fk_minutes}}
    for name, amp in (("fp32", False), ("bf16", True)):
        bc = [bc_run(windows, validation, args.preset, s, amp, args.bc_steps, args.batch_size, args.lr)
              for s in range(args.seeds)]
        fk = [train_fk("GET", s, args.fk_minutes, args.preset, progress=False, amp=amp) for s in range(args.seeds)]
        result[name] = {"bc_validation_mse": [r["validation_action_mse"] for r in bc],
                        "bc_validation_fk_mm": [r["validation_fk_mm"] for r in bc],
                        "bc_train_s": [r["train_s"] for r in bc],
                        "fk_new_graph_mm": [r["new_graph_mean_mm"] for r in fk],
                        "fk_samples": [r["samples"] for r in fk]}
    print(json.dumps(result))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
