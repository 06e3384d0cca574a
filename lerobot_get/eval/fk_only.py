"""GET-Zero Table 3: learn forward kinematics alone on the train hands, test on unseen graphs.

GET, ET and ET+DFS get only the self-model head. Each step draws hands uniformly from the 44 train
hands and joint angles uniformly within limits (or, with a dataset, half of them from its demo
states); the score is the mean per-joint position error (mm) on the 10 new_graph hands.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from lerobot_get.hands import hand_code, split_ids
from lerobot_get.policies.get.configuration_get import ABLATIONS, GETConfig
from lerobot_get.policies.get.modeling_get import GETModel, tokens
from lerobot_get.policies.get.structure import HandBank, joint_positions

MODELS = ("GET", "ET", "ET+DFS")
PAPER_MM = {"GET": (0.82, 0.81), "ET": (7.97, 1.36), "ET+DFS": (9.03, 3.22)}


def _config(model: str, preset: str) -> GETConfig:
    flags = ABLATIONS[model] | {"self_model": True}
    # no dropout: this is sub-millimetre regression of a deterministic function
    return GETConfig(preset=preset, history=1, dropout=0.0, device="cpu", push_to_hub=False, **flags)


def _inputs(bank: HandBank, codes: torch.Tensor, rng: torch.Generator, given: torch.Tensor | None = None):
    """Tokens, hand rows and true joint positions; angles uniform within limits, the first rows
    replaced by ``given`` angles (demo states) when there are any."""
    rows = bank(codes)
    q = rows["lower"] + (rows["upper"] - rows["lower"]) * torch.rand(len(codes), 16, generator=rng)
    if given is not None:
        q[: len(given)] = given
    q = q * rows["mask"]
    x = tokens(rows, q[:, None], q[:, None], torch.zeros(len(codes), 1, 2))
    return x, rows, joint_positions(rows, q)


def _model_step(model: GETModel, x, rows, amp: bool = False):
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=amp):  # the heads, hence fk, stay fp32
        return model(x, rows["mask"], rows["spd"], rows["parent_distance"], rows["child_distance"],
                     rows["dfs_position"])[1]


def joint_error_mm(model: GETModel, bank: HandBank, hand_id: str, samples: int = 2000, seed: int = 0,
                   amp: bool = False) -> float:
    """Mean over samples and joints of |predicted - true| joint position, mm."""
    rng = torch.Generator().manual_seed(seed)
    codes = torch.full((samples,), float(hand_code(hand_id)))
    x, rows, true = _inputs(bank, codes, rng)
    model.eval()
    with torch.no_grad():
        fk = _model_step(model, x, rows, amp)
    mask = rows["mask"]
    return float(((fk - true).norm(dim=-1)[mask]).mean() * 1000)


def _demo_states(root: Path, train: set[str]) -> tuple[torch.Tensor, torch.Tensor] | None:
    import pyarrow.parquet as pq

    table = pq.read_table(sorted((root / "data").glob("*/*.parquet")),
                          columns=["observation.state", "observation.hand_index"])
    codes = torch.tensor(table["observation.hand_index"].to_numpy(), dtype=torch.float32)
    keep = torch.from_numpy(np.isin(codes.numpy().astype(np.int64), [hand_code(h) for h in train]))
    if not keep.any():
        return None
    states = torch.tensor(np.stack(table["observation.state"].to_numpy()), dtype=torch.float32)
    return codes[keep], states[keep]


def train_fk(model_name: str, seed: int, minutes: float, preset: str = "small", batch_size: int = 16,
             lr: float = 2e-3, demos: tuple[torch.Tensor, torch.Tensor] | None = None, progress: bool = True,
             amp: bool = False) -> dict:
    """Train one model for ``minutes`` of wall time (warm-up, then cosine over the time budget).

    Small batches win on a CPU time budget: 3-minute GET runs on this 2-core machine reached 18.4 /
    6.0 / 2.8 / 1.7 / 1.3 mm on new_graph with batches of 256 / 128 / 64 / 32 / 16 (lr 2e-3). ``amp``:
    bf16 autocast for training and the error measurement."""
    torch.manual_seed(seed)
    rng = torch.Generator().manual_seed(seed)
    config = _config(model_name, preset)
    model = GETModel(config)
    bank = HandBank()
    train = split_ids("train")
    train_codes = torch.tensor([float(hand_code(h)) for h in train])
    optimizer = torch.optim.Adam(model.parameters(), lr=lr, betas=config.optimizer_betas)
    budget = minutes * 60
    start, steps = time.perf_counter(), 0
    bar = tqdm(desc=f"fk-only {model_name} seed {seed}", total=round(budget), unit="s",
               disable=None if progress else True, leave=False)
    model.train()
    while (elapsed := time.perf_counter() - start) < budget:
        fraction = elapsed / budget
        for group in optimizer.param_groups:
            group["lr"] = lr * min(1.0, fraction / 0.05) * 0.5 * (1 + math.cos(math.pi * fraction))
        codes = train_codes[torch.randint(len(train), (batch_size,), generator=rng)]
        given = None
        if demos is not None:  # half the batch from demo states
            pick = torch.randint(len(demos[0]), (batch_size // 2,), generator=rng)
            codes[: batch_size // 2], given = demos[0][pick], demos[1][pick]
        x, rows, true = _inputs(bank, codes, rng, given)
        fk = _model_step(model, x, rows, amp)
        mask = rows["mask"].float()
        loss = ((((fk - true) * 100) ** 2).sum(-1) * mask).sum() / (3 * mask.sum())  # cm^2: well-scaled for Adam
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), config.optimizer_grad_clip_norm)
        optimizer.step()
        steps += 1
        bar.update(round(time.perf_counter() - start) - bar.n)
    bar.close()
    new_graph = {h: round(joint_error_mm(model, bank, h, amp=amp), 3) for h in split_ids("new_graph")}
    train_error = float(np.mean([joint_error_mm(model, bank, h, samples=200, amp=amp) for h in train]))
    return {"model": model_name, "seed": seed, "steps": steps, "samples": steps * batch_size,
            "train_s": round(time.perf_counter() - start, 1), "new_graph_mm": new_graph,
            "new_graph_mean_mm": round(float(np.mean(list(new_graph.values()))), 3),
            "train_mean_mm": round(train_error, 3), "parameters": sum(p.numel() for p in model.parameters())}


def fk_only(seeds: int = 5, minutes: float = 6.0, preset: str = "small", out: str | Path = "outputs/fk_only",
            dataset: str | Path | None = None, models: tuple[str, ...] = MODELS, progress: bool = True) -> dict:
    """Every model x seed; writes ``runs.json`` (per run), ``table.json`` and ``fk_only.png`` into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    demos = _demo_states(Path(dataset), set(split_ids("train"))) if dataset else None
    runs_path = out / "runs.json"
    runs = json.loads(runs_path.read_text()) if runs_path.exists() else []
    settings = {"minutes": minutes, "preset": preset, "dataset": str(dataset) if dataset else None}
    runs = [r for r in runs if r.get("settings") == settings]
    for seed in range(seeds):
        for name in models:
            if any(r["model"] == name and r["seed"] == seed for r in runs):
                continue  # finished in an earlier, interrupted run
            runs.append(train_fk(name, seed, minutes, preset, demos=demos, progress=progress) | {"settings": settings})
            runs_path.write_text(json.dumps(runs, indent=1))
    table = {}
    for name in models:
        scores = [r["new_graph_mean_mm"] for r in runs if r["model"] == name and r["seed"] < seeds]
        table[name] = {"mean_mm": round(float(np.mean(scores)), 3), "std_mm": round(float(np.std(scores)), 3),
                       "seeds": len(scores)}
    (out / "table.json").write_text(json.dumps(table, indent=1))
    plot_table(table, out / "fk_only.png")
    return table


def plot_table(table: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(table)
    fig, ax = plt.subplots(figsize=(5, 3.2))
    x = np.arange(len(names))
    ax.bar(x - 0.2, [table[n]["mean_mm"] for n in names], 0.4, yerr=[table[n]["std_mm"] for n in names],
           label="lerobot_get", color="#4477aa", capsize=3)
    ax.bar(x + 0.2, [PAPER_MM[n][0] for n in names], 0.4, yerr=[PAPER_MM[n][1] for n in names], label="GET-Zero paper",
           color="#bbbbbb", capsize=3)
    ax.set_xticks(x, names)
    ax.set_ylabel("FK error on new_graph hands (mm)")
    ax.set_title(f"FK-only (Table 3), {table[names[0]]['seeds']} seed(s)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
