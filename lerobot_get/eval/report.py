"""The experiments' results as the paper shows them: per-row summaries over seeds, markdown tables,
grouped bars (Table 1, zero-shot) and New Graph curves (Fig. 5, data-hours)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lerobot_get.eval.paper import PAPER
from lerobot_get.eval.runs import FINAL, SELECTION, category_scores
from lerobot_get.files import write_atomic
from lerobot_get.hands import SPLITS

EXPERTS_ROW = "RL experts"
CATEGORY_NAMES = {"train": "Training", "validation": "Validation", "new_graph": "New Graph", "new_geo": "New Geo",
                  "new_graph_geo": "New Graph & Geo"}


def mean_std(values: list[float]) -> list[float]:
    """``[mean, std]`` of ``values`` (e.g. a category's deg/s over seeds), rounded to 3 decimals."""
    return [round(float(np.mean(values)), 3), round(float(np.std(values)), 3)]


def row_summary(runs: dict[int, dict], split: dict[str, list[str]]) -> dict:
    """The shape other tools read: per category ``[mean, std]`` over seeds of the category mean (deg/s),
    ``seeds``, ``per_hand`` ``[mean, std]`` over seeds; drops/min the same way beside them."""
    out, drops = {}, {}
    for category, hands in split.items():
        scores = [s for s in (category_scores(r, hands) for r in runs.values()) if s is not None]
        if scores:
            out[category] = mean_std([s[0] for s in scores])
            drops[category] = mean_std([s[1] for s in scores])
    scored_hands = [h for hands in split.values() for h in hands if any(h in r for r in runs.values())]
    return out | {"seeds": len(runs), "drops_per_min": drops,
                  "per_hand": {h: mean_std([r[h]["deg_per_s"] for r in runs.values() if h in r])
                               for h in scored_hands},
                  "per_hand_drops_per_min": {h: mean_std([r[h]["drops_per_min"] for r in runs.values() if h in r])
                                             for h in scored_hands}}


def write_table(out: Path, name: str, per_run: dict, split: dict, shown: dict, protocol: dict, config: dict,
                split_set_name: str, command: str, train_s: dict | None = None, selected: dict | None = None) -> dict:
    """``rows`` (see ``row_summary``), ``splits``, ``command``; the raw per-seed scores under ``runs``.
    ``selected``: row -> seed -> a run's ``selection.json`` (checkpoints chosen on validation; None: each
    run's final checkpoint), kept under ``selected`` and drawn as validation curves (``<name>_validation.png``)."""
    table = {"rows": {row: row_summary(runs, shown) for row, runs in per_run.items()}, "splits": split,
             "validation": split.get("validation", []),
             "selection": SELECTION if selected else FINAL, "selected": selected,
             "command": command, "scored": shown, "split_set": split_set_name, "protocol": protocol,
             "config": config, "train_s": train_s,
             "runs": {row: {str(seed): r for seed, r in runs.items()} for row, runs in per_run.items()}}
    write_atomic(out / f"{name}.json", json.dumps(table, indent=1))
    write_atomic(out / f"{name}.md", table_markdown(table))
    plot_table(table, out / f"{name}.png")
    if selected:
        plot_validation(table, out / f"{name}_validation.png")
    return table


def _cell(summary: dict, category: str) -> str:
    if category not in summary:
        return "–"
    (mean, std), drops = summary[category], summary["drops_per_min"][category][0]
    return f"{mean:.2f}{f' ± {std:.2f}' if summary['seeds'] > 1 else ''} ({drops:.1f})"


def table_markdown(table: dict) -> str:
    """The paper's layout: deg/s mean ± std over seeds (drops/min), then the paper's figures."""
    rows, shown = table["rows"], list(table["scored"])
    lines = ["| | " + " | ".join(CATEGORY_NAMES[c] for c in shown) + " |", "|---" * (len(shown) + 1) + "|"]
    for row, summary in rows.items():
        lines.append(f"| {row} | " + " | ".join(_cell(summary, c) for c in shown) + " |")
    baselines = [r for r in ("ET", "ET+DFS") if r in rows]
    if "GET" in rows and baselines:
        ratios = []
        for c in shown:
            best = max((rows[b][c][0] for b in baselines if c in rows[b]), default=None)
            get = rows["GET"][c][0] if c in rows["GET"] else None
            ratios.append(f"{get / best:.2f}x" if best and best > 0 and get is not None else "–")
        lines.append("| GET / best of " + ", ".join(baselines) + " | " + " | ".join(ratios) + " |")
    seeds = max((s["seeds"] for s in rows.values()), default=0)
    protocol = table["protocol"]
    if table.get("selected"):
        chosen = "; ".join(f"{row} " + " / ".join(str(s["step"]) for s in by_seed.values())
                           for row, by_seed in table["selected"].items())
        lines += ["", f"Checkpoint: {table['selection']}; chosen steps (per seed): {chosen}"]
    lines += ["", f"deg/s (drops/min), mean ± std over {seeds} seed(s); each category the mean over its hands; "
              f"{protocol['envs']} envs x {protocol['steps']} control steps per hand, seed {protocol['seed']}. "
              f"RL experts: the shipped experts, same protocol, hands with an expert only.",
              "Hands: " + "; ".join(f"{CATEGORY_NAMES[c]} {' '.join(table['scored'][c])}" for c in shown), "",
              "GET-Zero (paper, 5 seeds): | " + " | ".join(CATEGORY_NAMES[c] for c in SPLITS) + " |"]
    for row in rows:
        if row in PAPER:
            lines.append(f"- {row}: " + " | ".join(f"{PAPER[row][c]:.2f}" if c in PAPER[row] else "–" for c in SPLITS))
    return "\n".join(lines) + "\n"


def plot_table(table: dict, path: Path) -> Path:
    """Grouped bars: deg/s per category for each row, error bars = std over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = table["rows"]
    fig, ax = plt.subplots(figsize=(8, 4))
    width = 0.8 / max(len(rows), 1)
    shown = list(table["scored"])
    x = np.arange(len(shown))
    for i, (row, summary) in enumerate(rows.items()):
        values = [summary[c][0] if c in summary else np.nan for c in shown]
        errors = [summary[c][1] if c in summary else 0.0 for c in shown]
        ax.bar(x + (i - (len(rows) - 1) / 2) * width, values, width, yerr=errors, capsize=3, label=row)
    ax.set_xticks(x, [CATEGORY_NAMES[c] for c in shown])
    ax.set_ylabel("cube rotation (deg/s)")
    seeds = max((s["seeds"] for s in rows.values()), default=0)
    ax.set_title(f"deg/s by category ({table['split_set']} split set, {seeds} seed(s))")
    ax.axhline(0, color="black", linewidth=0.6)
    ax.legend(fontsize=8, ncols=min(len(rows), 4))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_validation(table: dict, path: Path) -> Path:
    """Mean validation deg/s of each run's checkpoints against training step (the early-stopping curves),
    one colour per row, one line per seed, the chosen checkpoint ringed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for i, (row, seeds) in enumerate(table["selected"].items()):
        for seed, selection in seeds.items():
            steps = sorted(selection["curve"], key=int)
            ax.plot([int(s) for s in steps], [selection["curve"][s][0] for s in steps], color=f"C{i}", marker=".",
                    label=row if seed == min(seeds) else None)
            ax.plot(int(selection["step"]), selection["curve"][str(selection["step"])][0], "o", mfc="none",
                    color=f"C{i}", markersize=10)
    ax.set_xlabel("training step")
    ax.set_ylabel("validation deg/s (mean of its hands)")
    ax.set_title(f"choosing each run's checkpoint on {len(table['validation'])} validation hands")
    ax.axhline(0, color="black", linewidth=0.6)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def curves(points: list[dict], key: str, values: list, rows: tuple[str, ...], name) -> dict:
    """row -> ``name(value)`` -> [mean, std] over seeds of the points' New Graph deg/s at each ``key`` value."""
    return {row: {name(v): mean_std([p["new_graph"] for p in points if p["row"] == row and p[key] == v])
                  for v in values} for row in rows}


def plot_curves(result: dict, path: Path, xlabel: str, title: str, log_x: bool = False) -> Path:
    """New Graph deg/s against the curves' x (train hands, demo hours), one line per row, error bars = std
    over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for row, curve in result["curves"].items():
        ax.errorbar([float(x) for x in curve], [v[0] for v in curve.values()], yerr=[v[1] for v in curve.values()],
                    marker="o", capsize=3, label=row)
    if log_x:
        ax.set_xscale("log")
        xs = sorted({float(x) for curve in result["curves"].values() for x in curve})
        ax.set_xticks(xs, [f"{x:g}" for x in xs])
        ax.minorticks_off()
    seeds = max(p["seed"] for p in result["points"]) + 1
    ax.set_xlabel(xlabel)
    ax.set_ylabel("New Graph deg/s (zero-shot)")
    ax.set_title(f"{title} ({seeds} seed(s))")
    ax.axhline(0, color="black", linewidth=0.6)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
